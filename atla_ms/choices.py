"""The named choices of the project's configs, as ``Literal`` types in one light module (no
torch, no simulator), so that configs, the command line and the code that implements each
choice all read them from here. Tests keep each in step with its implementation (the task
registry, the method table, the budgets)."""

from __future__ import annotations

from typing import Literal, get_args

TaskName = Literal["push", "lift", "sweep", "hammer"]
MethodName = Literal["atla", "at-tinyla", "at", "at-xl", "sac-la", "sac"]
ObsMode = Literal["state", "rgb"]
RobotMeshes = Literal["low", "full"]
LanguageMode = Literal["text", "random", "random-matched"]
Budget = Literal["tiny", "quick", "small", "medium", "large", "paper"]
Ablation = Literal[
    "no-meta-buffer", "crowbar-single-sentence", "trowel-no-handle", "random-language", "random-language-matched"
]
DescriptionAblation = Literal["crowbar-single-sentence", "trowel-no-handle"]
"""The ablations that edit a test tool's descriptions (also applicable to a trained run)."""
CheckpointName = Literal["best", "last"]
"""A trained run's checkpoints that adapt: the highest running training return, or the end."""
Split = Literal["train", "test"]


def options(choice) -> tuple[str, ...]:
    """The values of a ``Literal`` choice, in order."""
    return get_args(choice)
