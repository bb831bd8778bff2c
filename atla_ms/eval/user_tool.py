"""Your own tool, in one command (``atla-ms adapt``): import a mesh, describe it, adapt a
trained policy to it, and keep the adapted weights only where they beat the trained ones."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from atla_ms.errors import EvaluationError, LanguageError
from atla_ms.eval.curves import Curve, curve_of, paper_units
from atla_ms.eval.evaluation import open_trained_run, prior_replay
from atla_ms.eval.plots import plot_curves
from atla_ms.eval.statistics import Interval, normal_interval
from atla_ms.eval.video import adapt_here, record_policy, scores
from atla_ms.language.corpus import add_free_descriptions, user_corpus_dir
from atla_ms.learners.adaptation import PAPER_ROUND_EPISODES, PAPER_ROUNDS, EvaluationPlan, check_rounds
from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.checkpoint import save_checkpoint
from atla_ms.learners.local_adaptation import sac_from_state
from atla_ms.tools.importer import import_mesh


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
    """The same after the last round, from the same K starts (so the two are paired)."""
    selection_returns: tuple[list[float], list[float]]
    """The trained and the adapted weights' returns on K other starts, which decide what is kept."""
    kept: str
    """``adapted`` where the adapted weights beat the trained ones on the selection starts, else ``trained``."""
    tool_dir: Path
    """Where the imported tool lives (the user's library, test split)."""

    @property
    def before_return(self) -> Interval:
        """Mean and 95% interval over the reported starts."""
        return normal_interval(self.before_returns)

    @property
    def after_return(self) -> Interval:
        return normal_interval(self.after_returns)

    @property
    def change(self) -> Interval:
        """After minus before, paired by start, with its 95% interval."""
        return normal_interval(np.subtract(self.after_returns, self.before_returns))


def adapt_user_tool(
    run_dir: Path,
    mesh: Path,
    descriptions: list[str],
    *,
    name: str | None = None,
    scale: float = 1.0,
    mass: float = 0.3,
    iterations: int = PAPER_ROUNDS,
    seed: int = 0,
    out: Path | None = None,
    episodes: int = PAPER_ROUND_EPISODES,
    plan: EvaluationPlan = EvaluationPlan(),
    options: AdaptationOptions = AdaptationOptions(),
) -> UserToolResult:
    """Import ``mesh`` as a tool with its descriptions, embed them, adapt the trained policy to
    it, and save the better of the trained and the adapted weights, the reward curve and
    before/after videos. Before and after are reported on ``plan``'s K deterministic episodes
    on common starts; which weights are kept is decided on K other starts (``eval_set + 1``),
    so that the choice does not flatter the figures it is reported with."""
    check_rounds(iterations, episodes)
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
    prior = prior_replay(run, options)  # as do options that read a training replay the run did not save
    tool = import_mesh(mesh, name, scale=scale, mass=mass, split="test").tool
    add_free_descriptions(tool.name, texts, user_corpus_dir())
    run = run.with_tools([tool.name])
    out = Path(out or Path(run_dir) / "adapted" / tool.name)
    out.mkdir(parents=True, exist_ok=True)
    trained = run.trained_sac_state()
    before, _ = record_policy(run, sac_from_state(run, trained), tool.name, out / "before.mp4", seed=seed)
    result = adapt_here(
        run,
        trained,
        tool.name,
        iterations=iterations,
        episodes=episodes,
        seed=seed,
        plan=plan,
        options=options,
        prior=prior,
    )
    curve = curve_of(run, result)
    scale = paper_units(run.config.task)
    selection = EvaluationPlan(plan.episodes, plan.every, plan.eval_set + 1).starts(tool.name)
    chosen = {
        name: [scale * r for r in scores(run, weights, tool.name, selection)]
        for name, weights in (("trained", trained), ("adapted", result.sac_state))
    }
    kept = "adapted" if np.mean(chosen["adapted"]) > np.mean(chosen["trained"]) else "trained"
    state = result.sac_state if kept == "adapted" else trained
    checkpoint = save_checkpoint(
        out / "adapted.pt",
        {
            "identity": run.identity,
            "tool": tool.name,
            "sac": state,
            "kept": kept,
            "kept_round": result.kept_round,
            "returns": result.returns,
            "eval": {
                "updates": result.eval_updates,
                "returns": curve.eval_returns,
                "units": "paper",
                "episodes": plan.episodes,
                "selection": chosen,
            },
        },
    )
    after, _ = record_policy(run, sac_from_state(run, state), tool.name, out / "after.mp4", seed=seed)
    plot = plot_curves(out / "curve.png", [curve], f"adapting to {tool.name}")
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
        (chosen["trained"], chosen["adapted"]),
        kept,
        tool.directory,
    )
