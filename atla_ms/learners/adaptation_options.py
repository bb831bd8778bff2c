"""How a trained policy adapts to a new tool: the paper's Alg. 2 and its variants, as one
typed options record. It is validated here, once; the command line (tyro reads the fields
and their docstrings), the protocol's record in ``eval.json`` (``asdict``) and the reading of
older records (:meth:`AdaptationOptions.from_record`) all derive from the fields, so a new
variant is one field here and the code that reads it in :class:`~atla_ms.learners.learner.Learner`.

A field whose default is not the paper's carries its Alg. 2 value in its metadata
(:func:`paper`); a record written before a field existed adapted as Alg. 2 does, so it reads
with that value. One field differs today: the default's actor waits out the first round while
the critic learns from it (``critic_first_rounds``), which at the paper's rounds removed the
language methods' drop after round 1 at no measured cost to any method's final reward
(docs/results/findings.md, section 8).
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields
from typing import Annotated, Literal, Union

import tyro

from atla_ms.errors import ConfigError

Learn = Literal["both", "actor", "critic"]


def paper(value, **more) -> dict:
    """Field metadata: the value of the paper's Alg. 2, where the default differs from it."""
    return {"alg2": value, **more}


def _paper_value(f):
    return f.metadata.get("alg2", f.default if f.default is not MISSING else f.default_factory())


@dataclass(frozen=True)
class AdaptationOptions:
    """Variants of Alg. 2; ``AdaptationOptions.alg2()`` is the paper's as written."""

    fresh_optimizers: bool = False
    """Start the actor's and critic's Adam moments afresh instead of carrying those of the last
    training tool (whose direction the first updates on the new tool would still follow)."""
    warmup_transitions: int = 0
    """No update until the new tool's buffer holds this many transitions (the first rounds'
    updates otherwise fit the critic to 50 transitions)."""
    warmup_catch_up: bool = False
    """After the warm-up, make the updates it skipped as well (WSRL's warm-up keeps the update
    count; without this a warm-up also adapts less)."""
    lr: float | None = field(default=None, metadata={"was": "adapt_lr"})
    """The base learning rate while adapting (None: the run's): smaller steps move the policy
    less towards a critic refit to the new tool's few transitions."""
    replay_ratio: float | None = None
    """Sample reuse while adapting (None: the run's, 16: 0.125 updates per transition at batch
    128): more updates learn more from the new tool's few episodes, and overfit them sooner."""
    critic_first_transitions: int = 0
    """The actor head (and the entropy coefficient) stays as trained until the new tool's
    buffer holds this many transitions; the critic, the encoder and language head it trains,
    and the targets learn from the first round. A round's updates come after its transitions
    are in, so the value that keeps the actor out of round 1 alone is two rounds' worth (1000
    for 20-episode push rounds: 500 lets it learn in round 1)."""
    critic_first_rounds: int = field(default=1, metadata=paper(0))
    """The actor head (and the entropy coefficient) stays as trained through this many rounds'
    updates while the critic side learns from them, as ``critic_first_transitions`` does, but
    counted in rounds, so one value means the same for any round size and task. Its first
    updates then follow a critic that has seen the new tool under the trained policy, not a
    Reptile average's critic (Alg. 2: 0)."""
    actor_warmup_rounds: int = 0
    """Over the actor's first this many rounds of updates its learning rate rises linearly,
    update by update, from a small step to its full value (a learning-rate warm-up). Adam steps
    about the learning rate per weight whatever the gradient's scale, so the first rounds
    otherwise move the policy as far as any later one, on a critic that has seen least."""
    critic_anchor: float = 0.0
    """Weight of an L2 pull of the critic side (encoder, language head, critics) towards the
    trained weights, added to the critic loss: the critic refits to the new tool's few
    transitions only as far as their evidence outweighs the pull. Measured at ``medium``
    (W = 10, 100) it raises ATLA's final reward and leaves the dip after 5 rounds as deep."""
    actor_anchor: float = 0.0
    """Weight of a pull of the actor's deterministic action towards the trained policy's on
    the same states, added to the actor loss: the policy moves only where the critic's gain
    outweighs it (a trust region, as behaviour-regularised fine-tuning keeps one)."""
    conservative_critic: float = 0.0
    """Weight of a conservative penalty (CQL's) added to the critic loss: Q of actions the new
    tool's episodes did not take is pushed below Q of those they took, so the actor's first
    updates climb towards what was tried on this tool instead of towards where a critic
    trained on other tools guesses higher values (section 9 of the findings found those
    updates bound by where the critic points, not by their step). It applies to every critic
    update while adapting, prior rows of a mixed batch and a critic refit's included. Measured
    (findings, section 10): it costs at every weight tried."""
    calibrated_critic: bool = False
    """Cal-QL's calibration of the conservative penalty: Q of the policy's actions enters it no
    lower than the state's value under the episode's own policy (its discounted return to the
    horizon, plus the critic's value of the last state as the new tool's episodes arrive).
    Where the critic already values the policy's actions below what the data's policy got,
    the penalty only raises Q of the data's actions; it no longer pushes the rest down.
    Samples from the run's training replay carry no such value and stay uncalibrated.
    Measured (findings, section 12): within 0.04 of the uncalibrated penalty."""
    learn: Learn = "both"
    """Which side learns: ``both`` (Alg. 2); ``actor``: the actor head alone, on the trained
    critic and encoder (the critic side frozen); ``critic``: the critic side alone, its
    targets following (the actor frozen, so the policy acts as trained)."""
    freeze_encoder: bool = False
    """Hold the encoder (state layer and language head) as trained: the critic loss trains it
    and the actor reads its features, so a critic refit to the new tool's transitions would
    move the actor's input under it even where the actor head does not learn."""
    keep_best_round: bool = False
    """End with the weights whose own round of exploration episodes scored the highest mean
    return (the trained weights, which collect round 1, among them), instead of the last
    round's: a round's episodes are a free check of the weights that collected them. The
    last round's updates have no episodes of their own, so with this option they are never
    what a tool ends with. Selection, not better updates: a round that went wrong is no
    longer the one a tool keeps."""
    prior_fraction: float = field(default=0.0, metadata={"prior": True})
    """Share of each batch drawn from the run's own training replay (its meta buffer, or a
    baseline's replay), as meta-training's inner loop draws 30% of each batch from the meta
    buffer; 0: the new tool's transitions only (Alg. 2)."""
    critic_refit_updates: int = field(default=0, metadata={"prior": True})
    """Critic-only updates on the run's training replay before the first round's updates, the targets
    following: a meta-learner's parameters are an average (Reptile), so its critic is not the
    critic of its actor, whose gradient then points the actor the wrong way; this evaluates
    the actor first."""
    prefill_transitions: int = field(default=0, metadata={"prior": True})
    """Start the new tool's buffer with about this many transitions (whole episodes) from the
    run's training replay, as each tool visit of meta-training starts (Alg. 1, line 3)."""

    def __post_init__(self):
        counts = (
            "warmup_transitions", "critic_first_transitions", "critic_first_rounds", "actor_warmup_rounds",
            "prefill_transitions",
        )  # fmt: skip
        for name in (*counts, "critic_refit_updates"):
            if getattr(self, name) < 0:
                raise ConfigError(f"adaptation option {name} must be 0 or more, not {getattr(self, name)}")
        for name in ("critic_anchor", "actor_anchor", "conservative_critic"):
            weight = getattr(self, name)
            if not (math.isfinite(weight) and weight >= 0):
                raise ConfigError(f"the {name.replace('_', ' ')}'s weight must be 0 or more, not {weight}")
        if self.lr is not None and not (math.isfinite(self.lr) and self.lr > 0):
            raise ConfigError(f"the adaptation learning rate must be > 0, not {self.lr}")
        if self.replay_ratio is not None and not (math.isfinite(self.replay_ratio) and self.replay_ratio > 0):
            raise ConfigError(f"the adaptation replay ratio must be > 0, not {self.replay_ratio}")
        if self.learn not in ("both", "actor", "critic"):
            raise ConfigError(f"unknown adaptation option learn={self.learn!r}: choose both, actor or critic")
        if self.learn == "actor" and (self.critic_first_rounds or self.critic_first_transitions):
            raise ConfigError(
                "learn=actor holds the critic side, so with the critic first nothing learns until the actor may: "
                "add --critic-first-rounds 0 --critic-first-transitions 0, or start from the alg2 recipe"
            )
        if self.learn == "actor" and self.conservative_critic:
            raise ConfigError(
                "learn=actor holds the critic side, so a conservative critic penalty would never apply: "
                "drop --conservative-critic or learn both"
            )
        if self.calibrated_critic and not self.conservative_critic:
            raise ConfigError(
                "calibrated_critic calibrates the conservative penalty, which is off: add --conservative-critic W"
            )
        if not 0.0 <= self.prior_fraction < 1.0:
            raise ConfigError(
                f"prior_fraction is a share of each batch, 0 or more and below 1, not {self.prior_fraction}"
            )

    @classmethod
    def alg2(cls) -> AdaptationOptions:
        """The paper's Alg. 2 as written: SAC's updates from the first round on, with the
        trained run's optimiser state, on the new tool's transitions alone."""
        return cls(**{f.name: _paper_value(f) for f in fields(cls)})

    @property
    def needs_prior(self) -> bool:
        """Whether adapting reads the run's training replay (then it is loaded for the learner)."""
        return any(f.metadata.get("prior") and getattr(self, f.name) for f in fields(self))

    @property
    def changed(self) -> dict:
        """The options that differ from Alg. 2, by name (what a report calls the variant)."""
        paper_options = self.alg2()
        return {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if getattr(self, f.name) != getattr(paper_options, f.name)
        }

    @classmethod
    def from_record(cls, record: dict) -> AdaptationOptions:
        """The options a protocol record holds (nested, or the flat fields of a record written
        before options were a type); a field it lacks had not been made yet: Alg. 2's value."""
        values = {}
        for f in fields(cls):
            was = f.metadata.get("was")
            if f.name in record:
                values[f.name] = record[f.name]
            elif was in record:
                values[f.name] = record[was]
            else:
                values[f.name] = _paper_value(f)
        return cls(**values)


AdaptationRecipe = Union[  # noqa: UP007  (tyro reads the members' subcommand annotations)
    Annotated[
        AdaptationOptions,
        tyro.conf.subcommand(
            "default",
            default=AdaptationOptions(),
            description="the project's default adaptation: Alg. 2's updates, the actor waiting out round 1",
        ),
    ],
    Annotated[
        AdaptationOptions,
        tyro.conf.subcommand("alg2", default=AdaptationOptions.alg2(), description="the paper's Alg. 2 as written"),
    ],
]
"""How the command line offers the options: a recipe word (``default``, or ``alg2`` for the
paper's Alg. 2 as written) whose fields the flags after it change:
``atla-ms evaluate RUN alg2 --warmup-transitions 200``."""
