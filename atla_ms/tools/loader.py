"""Build a catalog tool as a simulated rigid body in a SAPIEN or ManiSkill scene.

Collision comes from the tool's precomputed convex parts (``decomposition="none"``), mass and
inertia are set explicitly from the visual solid, and the built bodies are checked: SAPIEN
skips collision shapes that fail to cook without telling anyone, and a tool without
collision falls through the table.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sapien
import trimesh

from atla_ms.tools.library import Tool, ToolError


class ToolLoadError(RuntimeError):
    """A tool was built without the collision shapes or the mass it should have."""


@lru_cache(maxsize=128)
def _unit_mass_inertia(visual_path: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centre of mass, principal inertia (per kg) and principal frame (wxyz) of a solid."""
    mesh = trimesh.load(visual_path, force="mesh", process=False)
    mesh.density = 1.0 / mesh.volume  # unit total mass
    components = np.asarray(mesh.principal_inertia_components, dtype=np.float64)
    frame = np.array(mesh.principal_inertia_vectors, dtype=np.float64).T  # columns = axes (a copy)
    if np.linalg.det(frame) < 0:
        frame[:, 2] *= -1
    quat = trimesh.transformations.quaternion_from_matrix(np.pad(frame, ((0, 1), (0, 1))) + np.diag([0, 0, 0, 1]))
    return np.asarray(mesh.center_mass, dtype=np.float64), np.maximum(components, 1e-9), quat


def configure_builder(builder, tool: Tool, mass: float | None = None, friction: float = 0.8, color=None):
    """Add the tool's visual, convex parts and inertia to a (SAPIEN or ManiSkill) actor builder."""
    mass = tool.mass if mass is None else float(mass)
    if not np.isfinite(mass) or mass <= 0:
        raise ToolError(f"tool mass must be a positive number of kg, got {mass}")
    material = sapien.physx.PhysxMaterial(static_friction=friction, dynamic_friction=friction, restitution=0.0)
    builder.add_multiple_convex_collisions_from_file(str(tool.collision_path), material=material, decomposition="none")
    builder.add_visual_from_file(
        str(tool.visual_path), material=sapien.render.RenderMaterial(base_color=list(color or tool.color))
    )
    com, inertia, quat = _unit_mass_inertia(str(tool.visual_path))
    builder.set_mass_and_inertia(mass, sapien.Pose(com, quat), inertia * mass)
    return builder


def check_built(entities, tool: Tool, mass: float) -> None:
    """Raise :class:`ToolLoadError` unless every built body has all convex parts and the mass."""
    for entity in entities:
        body = entity.find_component_by_type(sapien.physx.PhysxRigidDynamicComponent)
        if body is None:
            raise ToolLoadError(f"tool {tool.name!r}: built entity has no dynamic rigid body")
        shapes = body.get_collision_shapes()
        if len(shapes) != tool.num_convex_parts:
            raise ToolLoadError(
                f"tool {tool.name!r}: {len(shapes)} of {tool.num_convex_parts} convex parts were built "
                f"(SAPIEN failed to cook the others); re-import the tool to regenerate {tool.collision_path.name}"
            )
        if not np.isclose(body.mass, mass, rtol=1e-4):
            raise ToolLoadError(f"tool {tool.name!r}: built with mass {body.mass:.4f} kg instead of {mass:.4f} kg")


def build_tool(
    scene,
    tool: Tool,
    name: str | None = None,
    mass: float | None = None,
    pose=None,
    scene_idxs=None,
    friction: float = 0.8,
):
    """Build ``tool`` into ``scene`` (a ``sapien.Scene`` or a ManiSkill scene) and verify it.

    Returns a ``sapien.Entity`` for a plain SAPIEN scene, a ManiSkill ``Actor`` otherwise.
    """
    mass = tool.mass if mass is None else float(mass)
    builder = configure_builder(scene.create_actor_builder(), tool, mass=mass, friction=friction)
    if pose is not None:
        builder.set_initial_pose(pose)
    if scene_idxs is not None:
        builder.set_scene_idxs(scene_idxs)
    built = builder.build(name=name or tool.name)
    entities = getattr(built, "_objs", None) or [built]
    check_built(entities, tool, mass)
    return built
