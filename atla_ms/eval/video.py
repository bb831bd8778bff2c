"""Episode videos of a trained (or adapted) policy, and the one-command path from a user's
own mesh to an adapted policy."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from atla_ms.errors import LanguageError
from atla_ms.eval.protocol import Curve, EvaluationError, curve_of, open_trained_run, paper_units
from atla_ms.eval.report import plot_curves
from atla_ms.language.corpus import add_free_descriptions, user_corpus_dir
from atla_ms.learners.adaptation import EvaluationPlan, adapt, sac_from_state
from atla_ms.learners.checkpoint import save_checkpoint
from atla_ms.learners.rollout import make_collection_env, obs_arrays
from atla_ms.learners.run import Run
from atla_ms.learners.sac import SAC
from atla_ms.tasks.demo import write_video
from atla_ms.tasks.episode import make_task_env, run_episode
from atla_ms.tools import get_tool
from atla_ms.tools.importer import import_mesh


def record_policy(run: Run, sac: SAC, tool: str, path: Path, seed: int = 0) -> tuple[Path, float]:
    """One deterministic episode of ``sac``'s policy with ``tool``, as MP4; returns its return.
    The policy reads the tool's first description."""
    # An rgb policy sees the robot as it was trained to (low-poly); the video shows the same scene.
    meshes = "low" if run.config.obs == "rgb" else "full"
    env = make_task_env(
        run.config.task, run.config.obs, tools=[tool], render=True, sim_freq=run.config.sim_freq, robot_meshes=meshes
    )
    try:
        language = -1 if run.table is None else int(run.table.rows(tool)[0])
        steps = run_episode(
            env,
            lambda frame: sac.act(frame, language, deterministic=True),
            seed,
            observe=lambda obs: obs_arrays(obs, run.spec),
            record=True,
        )
        write_video(steps.frames, Path(path))
    finally:
        env.close()
    return Path(path), steps.episode_return


def _adapted_state(run: Run, state: dict, tool: str, iterations: int, seed: int, plan: EvaluationPlan | None = None):
    env = make_collection_env(run.config.task, run.config.obs, [tool], run.config.sim_freq)
    try:
        return adapt(run, state, tool, env, iterations=iterations, seed=seed, keep_state=True, plan=plan)
    finally:
        env.close()


def video(
    run_dir: Path, tool: str, out: Path, adapted: bool = False, iterations: int = 10, seed: int = 0
) -> tuple[Path, float]:
    get_tool(tool)
    run = open_trained_run(run_dir)
    state = run.trained_sac_state()
    if adapted:
        state = _adapted_state(run, state, tool, iterations, seed).sac_state
    return record_policy(run, sac_from_state(run, state), tool, out, seed=seed)


@dataclass
class UserToolResult:
    tool: str
    curve: Curve
    checkpoint: Path
    plot: Path
    before: Path
    after: Path
    before_returns: list[float]
    """Returns of the evaluation plan's K deterministic episodes before any update, in the
    paper's units (as ``atla-ms evaluate`` reports them)."""
    after_returns: list[float]
    """The same after the last update, from the same K starts (so the two are paired)."""
    tool_dir: Path
    """Where the imported tool lives (the user's library, test split)."""

    @property
    def before_return(self) -> float:
        return float(np.mean(self.before_returns))

    @property
    def after_return(self) -> float:
        return float(np.mean(self.after_returns))

    @property
    def change_stderr(self) -> float:
        """Standard error of the mean change, over the K paired starts."""
        change = np.subtract(self.after_returns, self.before_returns)
        return float(change.std(ddof=1) / np.sqrt(len(change)))

    @property
    def worse_after(self) -> bool:
        """Whether adapting lowered the return by more than twice the change's standard error."""
        return self.before_return - self.after_return > 2 * self.change_stderr


def adapt_user_tool(
    run_dir: Path,
    mesh: Path,
    descriptions: list[str],
    name: str | None = None,
    scale: float = 1.0,
    mass: float = 0.3,
    iterations: int = 10,
    seed: int = 0,
    out: Path | None = None,
    plan: EvaluationPlan = EvaluationPlan(),
) -> UserToolResult:
    """Import ``mesh`` as a tool with its descriptions, embed them, adapt the meta-trained
    policy to it, and save the adapted checkpoint, its reward curve and before/after videos.
    Before and after are judged by ``plan``'s K deterministic episodes on common starts: one
    episode each (what the videos show) varies more with its start than adaptation moves it."""
    if plan.episodes < 2:
        raise EvaluationError(
            f"the evaluation needs 2 or more episodes to compare before and after, not {plan.episodes}: "
            "give --eval-episodes 2 or more"
        )
    texts = [d.strip() for d in descriptions if d and d.strip()]
    if not texts:
        raise LanguageError("give at least one non-empty --describe: a sentence or two about the tool's shape and use")
    name = name or Path(mesh).stem.lower().replace(" ", "-").replace("_", "-")
    run = open_trained_run(run_dir)  # fails on a bad run before anything is imported
    tool = import_mesh(mesh, name, scale=scale, mass=mass, split="test").tool
    add_free_descriptions(tool.name, texts, user_corpus_dir())
    run = run.with_tools([tool.name])
    out = Path(out or Path(run_dir) / "adapted" / tool.name)
    out.mkdir(parents=True, exist_ok=True)
    trained = run.trained_sac_state()
    before, _ = record_policy(run, sac_from_state(run, trained), tool.name, out / "before.mp4", seed=seed)
    result = _adapted_state(run, trained, tool.name, iterations, seed, plan)
    curve = curve_of(run, result)
    checkpoint = save_checkpoint(
        out / "adapted.pt",
        {
            "identity": run.identity,
            "tool": tool.name,
            "sac": result.sac_state,
            "returns": result.returns,
            "eval": {
                "updates": result.eval_updates,
                "returns": curve.eval_returns,
                "units": "paper",
                "episodes": plan.episodes,
            },
        },
    )
    after, _ = record_policy(run, sac_from_state(run, result.sac_state), tool.name, out / "after.mp4", seed=seed)
    plot = plot_curves(out / "curve.png", [curve], f"adapting to {tool.name}")
    scale = paper_units(run.config.task)
    first, last = result.eval_episode_returns[0], result.eval_episode_returns[-1]
    return UserToolResult(
        tool.name,
        curve,
        checkpoint,
        plot,
        before,
        after,
        [x * scale for x in first],
        [x * scale for x in last],
        tool.directory,
    )
