"""The training configuration: one typed dataclass per concern, saved as ``config.json``.

Choices are ``Literal`` types and numbers have bounds, so a typo or an impossible value fails
while the command line is parsed (tyro) or the config is built, never after minutes of work.
Every field means the same for every method: what only meta-learning reads lives in
:class:`~atla_ms.learners.reptile.ReptileConfig`, what SAC reads (the baselines included) in
:class:`~atla_ms.learners.sac.SACConfig`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from typing import Annotated, Literal

import tyro

from atla_ms.choices import LanguageMode, MethodName, ObsMode, TaskName, options
from atla_ms.errors import ConfigError
from atla_ms.learners.methods import get_method
from atla_ms.learners.reptile import ReptileConfig
from atla_ms.learners.sac import SACConfig

MAX_DESCRIPTIONS_PER_TOOL = 800
#: The physics rate of every task before each task chose its own: what a config.json without
#: ``sim_freq`` ran at.
SIM_FREQ_BEFORE_PER_TASK = 100


@dataclass(frozen=True)
class CorpusEdit:
    """One of the paper's description ablations, applied to the corpus before embedding."""

    kind: Literal["replace", "remove"]
    """``replace``: the tool's descriptions become ``text`` alone; ``remove``: the phrase
    ``text`` is removed from each of them."""
    tool: str
    text: str

    def __post_init__(self):
        if self.kind not in ("replace", "remove"):
            raise ConfigError(f"unknown corpus edit {self.kind!r}: use 'replace' or 'remove'")
        if not self.tool or not self.text.strip():
            raise ConfigError(f"corpus edit {self.kind} needs a tool and a text, not {self.tool!r} / {self.text!r}")

    def apply(self, corpus):
        if self.kind == "replace":
            return corpus.with_replaced(self.tool, [self.text])
        return corpus.without_phrase(self.tool, self.text)


def _at_least(name: str, value, low) -> None:
    if value < low:
        raise ConfigError(f"{name} must be {low} or more, not {value}")


@dataclass(frozen=True)
class TrainConfig:
    """Everything a training run needs; saved as ``config.json`` in its run directory."""

    task: TaskName = "push"
    """Tool task."""
    method: MethodName = "atla"
    """The paper's methods (see docs/learners.md)."""
    obs: ObsMode = "state"
    """Observation mode."""
    iterations: int = 10
    """Meta iterations (one tool each); multi-task methods run iterations x B collection rounds."""
    base_iterations: int = 5
    """B: base iterations (collect + update) per meta update; the multi-task baselines make as
    many collection rounds per iteration, so that every method sees the same transitions."""
    episodes_per_collect: int = 1
    """Episodes collected per base iteration (the paper's budget implies 20)."""
    seed: int = 0
    tools: tuple[str, ...] | None = None
    """Training tools (default: the train split)."""
    descriptions_per_tool: int = 100
    """Descriptions per tool embedded for the run (up to 800; fewer embed faster)."""
    language: LanguageMode = "text"
    """text (the descriptions); random: a fixed standard-normal vector per description (a
    control whose vectors are about 7 times the descriptions' magnitude); random-matched: the
    same vectors rescaled to the descriptions' per-dimension mean and spread (a control on the
    descriptions' scale, without their meaning or their clustering by tool)."""
    corpus_edits: Annotated[tuple[CorpusEdit, ...], tyro.conf.Suppress] = ()
    """Ablation edits of the corpus (set by ``atla-ms experiment --ablation``, not a flag of train)."""
    sac: SACConfig = field(default_factory=SACConfig)
    reptile: ReptileConfig = field(default_factory=ReptileConfig)
    multitask_capacity: int = 100000
    """Replay capacity of the multi-task baselines (transitions)."""
    running_average: int = 10
    """Episodes per training tool in the running average that picks the best checkpoint (the
    mean over tools of each tool's latest returns, so every tool weighs the same)."""
    score_episodes: int = 0
    """Deterministic episodes (the policy's mean action, from common starts) per training tool
    that score the policy for checkpoints/best.pt every ``score_every`` iterations; 0: best.pt
    by the running return of the training episodes. At push `large` the running return picked
    ATLA's checkpoints badly both ways, where this score ranked them as the new tools did
    (docs/results/findings.md, section 11). It costs 27 x K episodes a scoring on the train split."""
    score_every: int = 10
    """Iterations between two scorings of the policy for best.pt (and one at the last iteration)."""
    checkpoint_every: int = 1
    """Write checkpoints/last.pt every this many iterations."""
    save_buffers: bool = True
    """Save replay buffers with last.pt so that a resumed run continues exactly."""
    torch_threads: int = 1
    """torch intra-op threads of the learner."""
    sim_freq: int | None = None
    """PhysX steps per second of the run's envs (None: the task's own, which config.json then
    records), so that a run keeps the physics it was trained with when a task's default
    changes (push moved from 100 to 50 Hz)."""
    overlap_collection: bool = False
    """Multi-task baselines: collect the next round while the learner updates on this one, with
    the weights from before that update (one round stale; the last round of an iteration is
    not overlapped, so checkpoints stay exact). Off: the paper's strictly sequential SAC."""

    def __post_init__(self):
        for name, choice in (("task", TaskName), ("obs", ObsMode), ("language", LanguageMode)):
            if getattr(self, name) not in options(choice):
                value = getattr(self, name)
                raise ConfigError(f"unknown {name} {value!r}: choose one of {', '.join(options(choice))}")
        method = get_method(self.method)
        for name, low in (
            ("iterations", 1),
            ("base_iterations", 1),
            ("episodes_per_collect", 1),
            ("descriptions_per_tool", 1),
            ("multitask_capacity", 1),
            ("running_average", 1),
            ("checkpoint_every", 1),
            ("torch_threads", 1),
            ("score_episodes", 0),
            ("score_every", 1),
        ):
            _at_least(name, getattr(self, name), low)
        if self.sim_freq is not None:
            _at_least("sim_freq", self.sim_freq, 1)
        if self.descriptions_per_tool > MAX_DESCRIPTIONS_PER_TOOL:
            raise ConfigError(
                f"descriptions_per_tool is at most {MAX_DESCRIPTIONS_PER_TOOL}, not {self.descriptions_per_tool}"
            )
        if self.tools is not None and not self.tools:
            raise ConfigError("tools is empty: give at least one tool name (see 'atla-ms tools list')")
        if not self.reptile.use_meta_buffer and not method.meta:
            raise ConfigError(
                f"reptile.use_meta_buffer=False applies to the meta methods (atla, at, ...), not {self.method}: "
                "the multi-task baselines keep no meta buffer to ablate"
            )
        if self.overlap_collection and method.meta:
            raise ConfigError(
                f"overlap_collection applies to the multi-task baselines (sac, sac-la), not {self.method}: "
                "Alg. 1 collects with the weights of the base update just made"
            )

    def resolved(self) -> TrainConfig:
        """This config with what the method decides written out (head width), so that
        ``config.json`` records what ran."""
        if self.sac.hidden is not None:
            return self
        return replace(self, sac=replace(self.sac, hidden=get_method(self.method).hidden))

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> TrainConfig:
        """The config of a ``config.json``, also one written before ``base_iterations`` and
        ``replay_ratio`` left ReptileConfig and corpus edits were typed."""
        if not isinstance(d, dict):
            raise ConfigError(f"a config must be a JSON object, not {type(d).__name__}")
        kwargs = {f.name: d[f.name] for f in fields(cls) if f.name in d}
        kwargs.setdefault("sim_freq", SIM_FREQ_BEFORE_PER_TASK)  # written before tasks chose their own
        sac, reptile = dict(d.get("sac") or {}), dict(d.get("reptile") or {})
        if "base_iterations" in reptile or "replay_ratio" in reptile:
            # Written by the first cut, which built every network at its method's width
            # whatever sac.hidden said (128 was recorded for at-xl's 256).
            kwargs.setdefault("base_iterations", reptile.pop("base_iterations", 5))
            sac.setdefault("replay_ratio", reptile.pop("replay_ratio", 16.0))
            sac["hidden"] = get_method(d.get("method", "atla")).hidden
        try:
            kwargs["sac"] = SACConfig(**sac)
            kwargs["reptile"] = ReptileConfig(**reptile)
            kwargs["corpus_edits"] = tuple(_corpus_edit(e) for e in d.get("corpus_edits") or ())
            if kwargs.get("tools") is not None:
                kwargs["tools"] = tuple(kwargs["tools"])
            return cls(**kwargs)
        except TypeError as exc:  # a field this version does not know, or a value of the wrong type
            raise ConfigError(f"config has a field or value this version cannot use ({exc})") from None


def _corpus_edit(value) -> CorpusEdit:
    if isinstance(value, str):  # written before edits were typed: 'replace:TOOL:TEXT'
        kind, _, rest = value.partition(":")
        tool, _, text = rest.partition(":")
        return CorpusEdit(kind, tool, text)
    return CorpusEdit(**value)
