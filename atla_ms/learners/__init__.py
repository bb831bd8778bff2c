"""Learners: networks, SAC, replay buffers, Reptile, methods, checkpoints and the in-process
driver. Plain torch, no Ray: the runtime wraps these classes."""

from atla_ms.learners.adaptation import adapt
from atla_ms.learners.methods import METHODS, MethodSpec, get_method
from atla_ms.learners.trainer import TrainConfig, Trainer

__all__ = ["METHODS", "MethodSpec", "TrainConfig", "Trainer", "adapt", "get_method"]
