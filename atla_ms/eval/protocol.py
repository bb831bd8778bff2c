"""The adaptation protocol (paper Sec. 5, Alg. 2) as a value: which tools, how many rounds of
how many episodes, the deterministic evaluation plan, how the learner adapts
(:class:`~atla_ms.learners.adaptation_options.AdaptationOptions`) and an optional description
ablation. Its record in ``eval.json`` is ``asdict(protocol)``; :meth:`AdaptationProtocol.from_record`
reads any record back, older layouts included, from the fields themselves.
"""

from __future__ import annotations

from dataclasses import MISSING, asdict, dataclass, field, fields, replace
from typing import Annotated

import tyro

from atla_ms.arguments import CommaSeparated
from atla_ms.choices import CheckpointName, DescriptionAblation
from atla_ms.errors import ConfigError
from atla_ms.learners.ablations import description_edits, get_ablation
from atla_ms.learners.adaptation import PAPER_ROUND_EPISODES, PAPER_ROUNDS, EvaluationPlan, check_rounds, round_episodes
from atla_ms.learners.adaptation_options import AdaptationOptions, AdaptationRecipe
from atla_ms.tools.library import tool_names


def before(value) -> dict:
    """Field metadata: the value in effect before the field existed (older records lack it)."""
    return {"before": value}


@dataclass(frozen=True)
class AdaptationProtocol:
    iterations: int = PAPER_ROUNDS
    """B_nu: adaptation rounds (collect + update) per tool."""
    episodes_per_iteration: Annotated[int | None, tyro.conf.arg(name="episodes")] = field(
        default=PAPER_ROUND_EPISODES, metadata=before(None)
    )
    """Exploration episodes per round (default: the paper's 20; ``--episodes None``: the run's
    episodes per collection, what earlier versions defaulted to and their records say)."""
    tools: CommaSeparated[str] | None = None
    """Comma-separated tools to adapt to (default: the test split)."""
    eval_seeds: tuple[int, ...] = (0,)
    """Seeds of the adaptations (each gives one curve per tool)."""
    eval_episodes: int = field(default=EvaluationPlan.episodes, metadata=before(0))
    """K: deterministic evaluation episodes per evaluation point (0: none, the first cut's protocol)."""
    eval_every: int = field(default=EvaluationPlan.every, metadata=before(2))
    """Evaluate before the first update, after every this many rounds and after the last."""
    eval_set: int = EvaluationPlan.eval_set
    """Which fixed sample of K start states and description draws per tool."""
    description_ablation: DescriptionAblation | None = None
    """A description edit (paper Fig. 5) applied to the trained run's descriptions while it
    adapts; only the edited tool is adapted (the default tools then) and its rows read
    METHOD (ABLATION)."""
    descriptions: int | None = None
    """Each adapted tool reads only the first this many of its descriptions (the run's sample),
    in its exploration and evaluation episodes alike (None: all of them, one drawn per episode).
    With 1 a language method's input stays fixed while it learns the tool, as a method without
    language has it."""
    checkpoint: CheckpointName = field(default="best", metadata=before("best"))
    """Which of the run's checkpoints adapts: best.pt, the highest running-average training
    return (a long budget can reach it early), or last.pt, where training ended."""
    options: Annotated[AdaptationRecipe, tyro.conf.arg(name="")] = field(default_factory=AdaptationOptions)
    """How the learner adapts."""

    def __post_init__(self):
        check_rounds(self.iterations, self.episodes_per_iteration)
        if not self.eval_seeds:
            raise ConfigError("eval seeds must be 1 or more")
        if self.tools is not None and not self.tools:
            raise ConfigError("tools is empty: name at least one tool, or leave it out for the test split")
        if self.eval_set < 0 or self.eval_episodes < 0 or self.eval_every < 1:
            raise ConfigError(
                "eval set and eval episodes must be 0 or more and eval every 1 or more, "
                f"not {self.eval_set} / {self.eval_episodes} / {self.eval_every}"
            )
        if self.descriptions is not None and self.descriptions < 1:
            raise ConfigError(f"descriptions must be 1 or more (or left out for all), not {self.descriptions}")
        if self.description_ablation is not None:
            edited = get_ablation(self.description_ablation).edited_tools
            if self.tools is None:  # by default, the tool the edit is about
                object.__setattr__(self, "tools", edited)
            if tuple(sorted(self.tools)) != edited:
                raise ConfigError(
                    f"the {self.description_ablation} ablation edits {', '.join(edited)} alone: adapt only that tool "
                    f"(--tools {','.join(edited)}); the other tools' curves would be the method's own"
                )

    @property
    def plan(self) -> EvaluationPlan:
        return EvaluationPlan(self.eval_episodes, self.eval_every, self.eval_set)

    @property
    def test_tools(self) -> list[str]:
        return list(self.tools or tool_names("test"))

    @property
    def edits(self) -> tuple:
        """The corpus edits of the description ablation (none without one)."""
        return description_edits(self.description_ablation)

    @property
    def ablations(self) -> tuple[str, ...]:
        """The ablations the protocol applies while adapting (its curves carry them)."""
        return () if self.description_ablation is None else (self.description_ablation,)

    def round_episodes(self, run_episodes: int) -> int:
        """Exploration episodes per round for a run that collects ``run_episodes`` at a time
        (a round of None episodes is the run's own)."""
        return round_episodes(self.episodes_per_iteration, run_episodes)

    def comparable(self, run_episodes: int) -> AdaptationProtocol:
        """This protocol as records of a run that collects ``run_episodes`` episodes at a time
        compare it: rounds of None episodes are the run's own, and without evaluation episodes
        the schedule means nothing, so it is set to the defaults."""
        same = replace(self, episodes_per_iteration=self.round_episodes(run_episodes))
        if self.eval_episodes:
            return same
        return replace(same, eval_every=EvaluationPlan.every, eval_set=EvaluationPlan.eval_set)

    def to_record(self) -> dict:
        return asdict(self)

    @classmethod
    def from_record(cls, record: dict) -> AdaptationProtocol:
        """The protocol of an ``eval.json``: a field the record lacks takes the value in effect
        before it existed; the options may be nested or, in older records, flat beside the rest.
        A record with a field this version does not know is a ConfigError."""
        option_names = {name for f in fields(AdaptationOptions) for name in (f.name, f.metadata.get("was")) if name}
        nested = record.get("options", {})
        unknown = sorted((set(record) - {f.name for f in fields(cls)} - option_names) | (set(nested) - option_names))
        if unknown:
            raise ConfigError(f"a protocol with fields this version does not know: {', '.join(unknown)}")
        values = {}
        for f in fields(cls):
            if f.name == "options":
                values[f.name] = AdaptationOptions.from_record(record.get("options", record))
            elif f.name in record:
                value = record[f.name]
                values[f.name] = tuple(value) if isinstance(value, list) else value
            else:
                default = f.default if f.default is not MISSING else f.default_factory()
                values[f.name] = f.metadata.get("before", default)
        return cls(**values)
