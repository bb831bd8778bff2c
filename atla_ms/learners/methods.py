"""The paper's methods as named configurations of one code path.

| method | meta-learning | language encoder | head width |
|---|---|---|---|
| ``atla`` | Reptile | ``minilm`` (offline stand-in for BERT-Base) | 128 |
| ``at-tinyla`` | Reptile | ``minilm-tiny`` (offline stand-in for BERT-Tiny) | 128 |
| ``at`` | Reptile | none | 128 |
| ``at-xl`` | Reptile | none | 256 (more parameters than ATLA's, as in the paper) |
| ``sac-la`` | multi-task SAC | ``minilm`` | 128 |
| ``sac`` | multi-task SAC | none | 128 |

Multi-task methods collect as many environment transitions as meta-learning does: one
multi-task round per base iteration of the meta-learner (``iterations x B`` rounds).
"""

from __future__ import annotations

from dataclasses import dataclass

from atla_ms.choices import MethodName, options
from atla_ms.errors import ConfigError


@dataclass(frozen=True)
class MethodSpec:
    name: str
    meta: bool
    encoder: str | None
    hidden: int = 128
    """Width of the actor and critic heads."""

    @property
    def uses_language(self) -> bool:
        return self.encoder is not None


METHODS: dict[str, MethodSpec] = {
    m.name: m
    for m in (
        MethodSpec("atla", True, "minilm"),
        MethodSpec("at-tinyla", True, "minilm-tiny"),
        MethodSpec("at", True, None),
        MethodSpec("at-xl", True, None, hidden=256),
        MethodSpec("sac-la", False, "minilm"),
        MethodSpec("sac", False, None),
    )
}


def get_method(name: str) -> MethodSpec:
    if name not in METHODS:
        raise ConfigError(f"unknown method {name!r}: choose one of {', '.join(METHODS)}")
    return METHODS[name]


assert tuple(METHODS) == options(MethodName), "choices.MethodName lists the methods of METHODS"
