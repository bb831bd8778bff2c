"""Tool-library benchmarks: loading every tool, and simulating a tool vs a primitive box.

Baselines (same run): building a plain box actor, and stepping a scene whose only dynamic
body is a box of the same mass.
"""

from __future__ import annotations

import time

import sapien

from atla_ms.tools import list_tools
from atla_ms.tools.loader import build_tool
from benchmarks.common import Figure


def _scene() -> sapien.Scene:
    scene = sapien.Scene()
    scene.set_timestep(1 / 100)
    scene.add_ground(0.0)
    return scene


def _box(scene: sapien.Scene, name: str = "box") -> sapien.Entity:
    builder = scene.create_actor_builder()
    builder.add_box_collision(half_size=[0.1, 0.02, 0.015])
    builder.add_box_visual(half_size=[0.1, 0.02, 0.015])
    builder.set_mass_and_inertia(0.2, sapien.Pose(), [1e-4, 1e-3, 1e-3])
    builder.set_initial_pose(sapien.Pose([0, 0, 0.0151]))
    return builder.build(name)


def bench_load(tools) -> list[Figure]:
    scene = _scene()
    start = time.perf_counter()
    for tool in tools:
        scene.remove_entity(build_tool(scene, tool, mass=0.2, pose=sapien.Pose([0, 0, tool.rest_height])))
    per_tool = (time.perf_counter() - start) / len(tools)
    start = time.perf_counter()
    for _ in tools:
        scene.remove_entity(_box(scene))
    per_box = (time.perf_counter() - start) / len(tools)
    return [
        Figure(f"load one tool ({len(tools)} tools, mean)", per_tool * 1e3, per_box * 1e3, "ms", higher_is_better=False)
    ]


def bench_steps(tools, steps: int = 2000) -> list[Figure]:
    def steps_per_second(add) -> float:
        scene = _scene()
        add(scene)
        start = time.perf_counter()
        for _ in range(steps):
            scene.step()
        return steps / (time.perf_counter() - start)

    box_rate = steps_per_second(_box)
    figures = []
    for tool in tools:
        rate = steps_per_second(
            lambda s, tool=tool: build_tool(s, tool, mass=0.2, pose=sapien.Pose([0, 0, tool.rest_height]))
        )
        figures.append(
            Figure(f"physics steps/s with {tool.name} ({tool.num_convex_parts} parts)", rate, box_rate, "steps/s")
        )
    return figures


def run(quick: bool = False) -> list[Figure]:
    tools = list_tools()
    chosen = [t for t in tools if t.name in ("hammer", "crowbar", "whisk", "wok")] if quick else tools
    return bench_load(tools) + bench_steps(chosen, steps=500 if quick else 2000)
