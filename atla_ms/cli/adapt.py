"""``atla-ms adapt`` (your own tool, adapted to in one command) and ``atla-ms video``."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import tyro

from atla_ms.cli import Command
from atla_ms.learners.adaptation import PAPER_ROUND_EPISODES, PAPER_ROUNDS, EvaluationPlan
from atla_ms.learners.adaptation_options import AdaptationOptions, AdaptationRecipe


@dataclass(frozen=True)
class Video:
    run_dir: tyro.conf.Positional[Path]
    tool: str
    adapted: bool = False
    """Adapt to the tool first (the two options below; without --adapted they are not read)."""
    iterations: int = PAPER_ROUNDS
    """Adaptation rounds (B_nu)."""
    episodes: int = PAPER_ROUND_EPISODES
    """Exploration episodes per adaptation round (the paper's 20)."""
    out: Path | None = None
    """MP4 path (default: RUN_DIR/TOOL[-adapted].mp4)."""


def video(o: Video) -> int:
    from atla_ms.eval.video import video

    out = o.out or o.run_dir / f"{o.tool}{'-adapted' if o.adapted else ''}.mp4"
    path, total = video(o.run_dir, o.tool, out, adapted=o.adapted, iterations=o.iterations, episodes=o.episodes)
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
    iterations: int = PAPER_ROUNDS
    """Adaptation rounds."""
    episodes: int = PAPER_ROUND_EPISODES
    """Exploration episodes per round (the paper's 20)."""
    eval_episodes: int = EvaluationPlan.episodes
    """Deterministic episodes that measure the return before and after adapting."""
    options: Annotated[AdaptationRecipe, tyro.conf.arg(name="")] = field(default_factory=AdaptationOptions)
    """How to adapt: a recipe word (default, alg2), then its options."""


def adapt(o: Adapt) -> int:
    from atla_ms.eval.user_tool import adapt_user_tool

    r = adapt_user_tool(
        o.run_dir,
        o.mesh,
        list(o.describe),
        name=o.name,
        scale=o.scale,
        mass=o.mass,
        iterations=o.iterations,
        episodes=o.episodes,
        plan=EvaluationPlan(episodes=o.eval_episodes),
        options=o.options,
    )
    print(f"adapted to {r.tool}: exploration returns per round " + ", ".join(f"{x:.2f}" for x in r.curve.returns))
    points = ", ".join(f"{u}: {x:.2f}" for u, x in zip(r.curve.eval_updates, r.curve.eval_returns))
    print(f"deterministic return (mean of {len(r.before_returns)} episodes, same starts) after N rounds: {points}")
    print(
        f"before {r.before_return}, after {r.after_return}; change {r.change} "
        "(95% intervals over the paired starts; the paper's reward units)"
    )
    trained, adapted = (sum(x) / len(x) for x in r.selection_returns)
    print(
        f"kept the {r.kept} weights: on {len(r.selection_returns[0])} other starts the adapted policy scored "
        f"{adapted:.2f}, the trained one {trained:.2f}"
        + ("" if r.kept == "adapted" else " (adapting did not help this tool; the checkpoint holds the trained policy)")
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
