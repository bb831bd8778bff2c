"""``atla-ms adapt`` (your own tool, adapted to in one command) and ``atla-ms video``."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import tyro

from atla_ms.cli import Command
from atla_ms.learners.adaptation_options import AdaptationOptions


@dataclass(frozen=True)
class Video:
    run_dir: tyro.conf.Positional[Path]
    tool: str
    adapted: bool = False
    """Adapt to the tool first (B_nu rounds)."""
    iterations: int = 10
    out: Path | None = None
    """MP4 path (default: RUN_DIR/TOOL[-adapted].mp4)."""


def video(o: Video) -> int:
    from atla_ms.eval.video import video

    out = o.out or o.run_dir / f"{o.tool}{'-adapted' if o.adapted else ''}.mp4"
    path, total = video(o.run_dir, o.tool, out, adapted=o.adapted, iterations=o.iterations)
    print(f"{o.tool} ({'after' if o.adapted else 'before'} adaptation): return {total:.3f}; video: {path}")
    return 0


@dataclass(frozen=True)
class Adapt:
    run_dir: tyro.conf.Positional[Path]
    """A trained run."""
    mesh: Path
    """Your tool's mesh file (OBJ, STL, PLY, GLB, ...)."""
    describe: Annotated[tuple[str, ...], tyro.conf.UseAppendAction] = ()
    """A description of the tool (repeatable)."""
    name: str | None = None
    """Tool name (default: from the file name)."""
    scale: float = 1.0
    """Metres per file unit."""
    mass: float = 0.3
    iterations: int = 10
    """Adaptation rounds."""
    eval_episodes: int = 40
    """Deterministic episodes that measure the return before and after adapting."""
    options: Annotated[AdaptationOptions, tyro.conf.arg(name="")] = field(default_factory=AdaptationOptions)


def adapt(o: Adapt) -> int:
    from atla_ms.eval.user_tool import adapt_user_tool
    from atla_ms.learners.adaptation import EvaluationPlan

    r = adapt_user_tool(
        o.run_dir,
        o.mesh,
        list(o.describe),
        name=o.name,
        scale=o.scale,
        mass=o.mass,
        iterations=o.iterations,
        plan=EvaluationPlan(episodes=o.eval_episodes),
        options=o.options,
    )
    print(f"adapted to {r.tool}: exploration returns per round " + ", ".join(f"{x:.2f}" for x in r.curve.returns))
    points = ", ".join(f"{u}: {x:.2f}" for u, x in zip(r.curve.eval_updates, r.curve.eval_returns))
    print(f"deterministic return (mean of {len(r.before_returns)} episodes, same starts) after N rounds: {points}")
    print(
        f"before {r.before_return:.2f}, after {r.after_return:.2f}: change "
        f"{r.after_return - r.before_return:+.2f} +- {r.change_stderr:.2f} (standard error over the paired starts; "
        "the paper's reward units)"
    )
    if r.worse_after:
        print(
            "note: adaptation lowered the return on this tool; the trained policy (best.pt) did better "
            "(docs/results/findings.md)"
        )
    print(
        f"{r.tool} stays in your tool library, test split ({r.tool_dir}): experiments and evaluations "
        "that take the test split by default include it; delete that folder to leave it out"
    )
    for label, path in (
        ("checkpoint", r.checkpoint),
        ("curve", r.plot),
        ("video before (one episode)", r.before),
        ("video after (one episode)", r.after),
    ):
        print(f"{label}: {path}")
    return 0


COMMANDS = {
    "video": Command(Video, video, "record an episode of a run's policy, before or after adaptation"),
    "adapt": Command(Adapt, adapt, "your own tool: import a mesh, describe it, adapt a trained policy to it"),
}
