"""``atla-ms tasks``: the four ManiSkill tool tasks (list, demo, scripted, pointcloud)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from atla_ms.arguments import CommaSeparated
from atla_ms.choices import Split, TaskName
from atla_ms.cli import Command


@dataclass(frozen=True)
class ListTasks:
    pass


def list_tasks(o: ListTasks) -> int:
    from atla_ms.tasks import TASKS

    print(f"{'task':<8}{'environment':<16}{'action':<22}{'horizon':>8}  {'tool kg':>7}  views")
    for name, (env_id, spec) in TASKS.items():
        action = f"{len(spec.axes)}-D ({','.join(spec.axes)})"
        print(f"{name:<8}{env_id:<16}{action:<22}{spec.horizon:>8}  {spec.tool_mass:>7g}  {' + '.join(spec.views)}")
    return 0


@dataclass(frozen=True)
class Demo:
    task: TaskName
    tool: str
    policy: Literal["scripted", "random"] = "scripted"
    seed: int = 0
    video: Path | None = None
    """Write an MP4 of the episode here."""
    image: Path | None = None
    """Write the last frame as PNG here (default: beside the video)."""


def demo(o: Demo) -> int:
    from atla_ms.tasks.demo import demo_episode

    image = o.image or (o.video.with_suffix(".png") if o.video else None)
    result = demo_episode(o.task, o.tool, policy=o.policy, seed=o.seed, video=o.video, image=image)
    print(
        f"{result.task} with {result.tool} ({result.policy} policy): return {result.episode_return:.3f} "
        f"over {result.steps} steps, normalised return {result.normalized_return:.3f}, "
        f"final normalised reward {result.final_normalized_reward:.3f}, success {result.success}"
    )
    for label, path in (("video", result.video), ("image", result.image)):
        if path is not None:
            print(f"{label}: {path}")
    return 0


@dataclass(frozen=True)
class Scripted:
    task: TaskName
    split: Split = "train"
    tools: CommaSeparated[str] | None = None
    """Comma-separated tool names (default: the whole split)."""
    seeds: int = 1
    csv: Path | None = None
    """Also write the per-episode figures here."""


def scripted(o: Scripted) -> int:
    from atla_ms.tasks.demo import evaluate_scripted, write_scripted_csv
    from atla_ms.tools import tool_names

    results = evaluate_scripted(o.task, list(o.tools or tool_names(o.split)), seeds=o.seeds)
    print(f"{'tool':<13}{'norm. return':>13}{'final norm. reward':>20}{'success':>9}")
    for r in results:
        print(f"{r.tool:<13}{r.normalized_return:>13.3f}{r.final_normalized_reward:>20.3f}{str(r.success):>9}")

    def mean(key: str) -> float:
        return sum(getattr(r, key) for r in results) / len(results)

    print(
        f"{'mean':<13}{mean('normalized_return'):>13.3f}{mean('final_normalized_reward'):>20.3f}{mean('success'):>9.2f}"
    )
    if o.csv:
        write_scripted_csv(o.csv, results)
        print(f"wrote {o.csv}")
    return 0


@dataclass(frozen=True)
class Pointcloud:
    task: TaskName
    tool: str = "hammer"
    out: Path | None = None
    """PNG path (default: TASK-pointcloud.png)."""
    seed: int = 0


def pointcloud(o: Pointcloud) -> int:
    from atla_ms.tasks.pointcloud import plot_pointcloud
    from atla_ms.tools import get_tool

    get_tool(o.tool)
    print(f"wrote {plot_pointcloud(o.task, o.tool, o.out or Path(f'{o.task}-pointcloud.png'), o.seed)}")
    return 0


COMMANDS = {
    "list": Command(ListTasks, list_tasks, "the tasks with their action dims, horizons and views"),
    "demo": Command(Demo, demo, "record one episode with a scripted or random policy"),
    "scripted": Command(Scripted, scripted, "run the scripted policy over tools and report per-tool returns"),
    "pointcloud": Command(Pointcloud, pointcloud, "a picture of one reset scene's pointcloud observation"),
}
