"""The ablations, in one registry: what each changes in a training config, which methods it
applies to, whether it can also be applied to a trained run while it adapts, and how a run's
ablations are read back from its config. Reports keep a curve's method and its ablations
apart (``Curve.method``, ``Curve.ablations``); :func:`label` joins them for a table row."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

from atla_ms.choices import Ablation, DescriptionAblation, LanguageMode, options
from atla_ms.errors import ConfigError
from atla_ms.learners.config import CorpusEdit, TrainConfig
from atla_ms.learners.methods import get_method


@dataclass(frozen=True)
class AblationSpec:
    name: str
    summary: str
    changes: Literal["meta-learning", "language"]
    """What it takes away; a method without it is left unchanged, so is refused."""
    language: LanguageMode = "text"
    use_meta_buffer: bool = True
    corpus_edits: tuple[CorpusEdit, ...] = ()

    @property
    def at_adaptation(self) -> bool:
        """A description edit touches a test tool only, which meta-training never reads: it can
        be applied to a trained run while it adapts, pairing the two on the same weights."""
        return bool(self.corpus_edits)

    @property
    def edited_tools(self) -> tuple[str, ...]:
        return tuple(sorted({e.tool for e in self.corpus_edits}))

    def applies_to(self, method: str) -> bool:
        spec = get_method(method)
        return spec.meta if self.changes == "meta-learning" else spec.uses_language

    def train(self, config: TrainConfig) -> TrainConfig:
        """``config`` trained with this ablation."""
        reptile = replace(config.reptile, use_meta_buffer=self.use_meta_buffer)
        return replace(config, language=self.language, corpus_edits=self.corpus_edits, reptile=reptile)

    def trained_into(self, config: TrainConfig) -> bool:
        """Whether a run of ``config`` was trained with this ablation."""
        if not self.use_meta_buffer:
            return not config.reptile.use_meta_buffer
        if self.language != "text":
            return config.language == self.language
        return config.corpus_edits == self.corpus_edits


ABLATIONS: dict[str, AblationSpec] = {
    a.name: a
    for a in (
        AblationSpec(
            "no-meta-buffer",
            "ATLA without the meta replay buffer (paper Sec. 5)",
            "meta-learning",
            use_meta_buffer=False,
        ),
        AblationSpec(
            "crowbar-single-sentence",
            "the crowbar described only by 'A crowbar is a long and thin bar.' (paper Fig. 5a)",
            "language",
            corpus_edits=(CorpusEdit("replace", "crowbar", "A crowbar is a long and thin bar."),),
        ),
        AblationSpec(
            "trowel-no-handle",
            "'handle' removed from all of the trowel's descriptions (paper Fig. 5b)",
            "language",
            corpus_edits=(CorpusEdit("remove", "trowel", "handle"),),
        ),
        AblationSpec(
            "random-language",
            "each description replaced by a fixed standard-normal vector of the same size (a control)",
            "language",
            language="random",
        ),
        AblationSpec(
            "random-language-matched",
            "as random-language, with the descriptions' per-dimension mean and spread (a control)",
            "language",
            language="random-matched",
        ),
    )
}
assert tuple(ABLATIONS) == options(Ablation), "choices.py lists them"
assert tuple(n for n, a in ABLATIONS.items() if a.at_adaptation) == options(DescriptionAblation), "choices.py too"


def get_ablation(name: str) -> AblationSpec:
    if name not in ABLATIONS:
        raise ConfigError(f"unknown ablation {name!r}: choose one of {', '.join(ABLATIONS)}")
    return ABLATIONS[name]


def description_edits(name: str | None) -> tuple[CorpusEdit, ...]:
    """The corpus edits of a description ablation applied while adapting (none for None)."""
    if name is None:
        return ()
    ablation = get_ablation(name)
    if not ablation.at_adaptation:
        choices = ", ".join(options(DescriptionAblation))
        raise ConfigError(f"{name} is not a description ablation, which a trained run can adapt with: use {choices}")
    return ablation.corpus_edits


def trained_ablations(config: TrainConfig) -> tuple[str, ...]:
    """The ablations a run was trained with, read from its config."""
    return tuple(name for name, a in ABLATIONS.items() if a.trained_into(config))


def label(method: str, ablations: tuple[str, ...] = ()) -> str:
    """A report's row name: ``atla (no-meta-buffer, crowbar-single-sentence)``."""
    return method + (f" ({', '.join(ablations)})" if ablations else "")


def parse_label(text: str) -> tuple[str, tuple[str, ...]]:
    """The method and ablations of a :func:`label` (results files written before the two were
    columns of their own held the label)."""
    method, _, rest = text.partition(" (")
    return method, tuple(a for a in rest.removesuffix(")").split(", ") if a)
