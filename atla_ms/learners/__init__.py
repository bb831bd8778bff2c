"""Learners: networks, SAC, replay buffers, Reptile, methods, the run, checkpoints and the
training loop. Plain torch, no Ray: the runtime serves these classes as actors."""

from atla_ms.learners.config import CorpusEdit, TrainConfig
from atla_ms.learners.learner import Learner, LearnerSpec, Mode
from atla_ms.learners.local_adaptation import adapt
from atla_ms.learners.methods import METHODS, MethodSpec, get_method
from atla_ms.learners.run import Run
from atla_ms.learners.trainer import Trainer, start_trainer

__all__ = [
    "METHODS",
    "CorpusEdit",
    "Learner",
    "LearnerSpec",
    "MethodSpec",
    "Mode",
    "Run",
    "TrainConfig",
    "Trainer",
    "adapt",
    "get_method",
    "start_trainer",
]
