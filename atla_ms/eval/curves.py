"""An adaptation curve as reports keep it: in the paper's units, with the method and the
ablations of the run (and of the adaptation) as fields of their own.

Rewards are reported in the paper's units: the envs return ManiSkill's ``normalized_dense``
reward (the paper's reward divided by its maximum: 1, 0.6, 0.7, 0.7 for push, lift, sweep,
hammer), which training uses as it is; curves are multiplied back by that maximum.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from atla_ms.eval.statistics import Scores
from atla_ms.learners.ablations import label, parse_label, trained_ablations
from atla_ms.learners.adaptation import METRICS, AdaptationResult, RewardCurve
from atla_ms.learners.run import Run
from atla_ms.tasks import TASKS


@dataclass
class Curve(RewardCurve):
    method: str
    train_seed: int
    eval_seed: int
    tool: str
    returns: list[float]
    """Exploration returns per adaptation round, in the paper's units."""
    successes: list[float] = field(default_factory=list)
    eval_updates: list[int] = field(default_factory=list)
    """After how many rounds (each round collects, then updates) each evaluation point was made."""
    eval_returns: list[float] = field(default_factory=list)
    """Deterministic evaluation returns after ``eval_updates`` rounds, in the paper's units."""
    eval_successes: list[float] = field(default_factory=list)
    ablations: tuple[str, ...] = ()
    """What the run was trained with, then what the adaptation applied (registry names)."""
    kept_round: int | None = None
    """With ``keep_best_round``: how many rounds were collected before the round whose weights it
    ended with (0: the trained ones); None: the last round's."""

    @property
    def label(self) -> str:
        """The row of a report: ``atla (no-meta-buffer)``; an ablated run is never pooled with its method."""
        return label(self.method, self.ablations)

    @classmethod
    def from_dict(cls, data: dict) -> Curve:
        """A curve of ``eval.json``; older records held the label in ``method``."""
        values = {f.name: data[f.name] for f in fields(cls) if f.name in data}
        if "ablations" in data:
            values["ablations"] = tuple(data["ablations"])
        else:
            values["method"], values["ablations"] = parse_label(data["method"])
        return cls(**values)


def paper_units(task: str) -> float:
    """What turns a return of the envs' ``normalized_dense`` reward into the paper's units."""
    return TASKS[task][1].max_reward


def curve_of(run: Run, result: AdaptationResult, adapted_with: tuple[str, ...] = ()) -> Curve:
    """One adaptation's curve: in the paper's units, with the run's ablations and those of the adaptation."""
    scale = paper_units(run.config.task)
    return Curve(
        run.config.method,
        run.config.seed,
        result.seed,
        result.tool,
        [x * scale for x in result.returns],
        result.successes,
        result.eval_updates,
        [x * scale for x in result.eval_returns],
        result.eval_successes,
        tuple(dict.fromkeys([*trained_ablations(run.config), *adapted_with])),
        result.kept_round,
    )


def labels(curves: list[Curve]) -> list[str]:
    """The report rows the curves make, in order of appearance."""
    return list(dict.fromkeys(c.label for c in curves))


def summarize(curves: list[Curve]) -> dict[tuple[str, str], dict[str, float]]:
    """(label, tool) -> mean/std over seeds of each metric (:data:`METRICS`); the std is the
    population SD (ddof 0), as every per-tool "±" of the reports."""
    groups: dict[tuple[str, str], list[Curve]] = {}
    for c in curves:
        groups.setdefault((c.label, c.tool), []).append(c)
    out = {}
    for key, cs in groups.items():
        out[key] = {"n": len(cs)}
        for metric in METRICS:
            values = np.array([getattr(c, metric) for c in cs])
            out[key].update({f"{metric}_mean": float(values.mean()), f"{metric}_std": float(values.std())})
    return out


def scores(curves: list[Curve], row: str, metric: str) -> Scores:
    """(tool, train seed) -> ``metric`` of the curves of report row ``row``, averaged over evaluation seeds."""
    grouped: dict[tuple[str, int], list[float]] = {}
    for c in curves:
        if c.label == row:
            grouped.setdefault((c.tool, c.train_seed), []).append(getattr(c, metric))
    return {key: float(np.mean(v)) for key, v in grouped.items()}
