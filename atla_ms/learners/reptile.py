"""Reptile meta-learning over the SAC base learner (paper Alg. 1, N = 1).

The meta step treats ``theta - theta'`` (meta parameters minus the adapted ones) as a
pseudo-gradient for a meta optimiser: plain SGD with learning rate alpha is exactly the
paper's ``theta <- theta + alpha (theta' - theta)``; Adam (lr 1e-3, the default) is how the
paper's "meta learning rate 1e-3" reads naturally.

The learner exposes the algorithm's steps so that ``Trainer.meta_iteration`` sequences
them, through a ``Learner`` in this process or a learner actor on Ray::

    begin_tool()                  # reset the base buffer from meta samples
    for m in range(M):
        begin_adaptation()        # theta' <- theta
        for b in range(B):
            if m == 0: add_episodes(collect(...))
            base_update()         # replay-ratio many SAC updates, 30% meta samples
        meta_update()             # theta <- meta_opt(theta, theta - theta')
    end_tool()                    # new base episodes join the meta buffer
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch

from atla_ms.errors import ConfigError
from atla_ms.learners.buffers import Episode, ReplayBuffer, sample_mixed
from atla_ms.learners.sac import SAC


@dataclass(frozen=True)
class ReptileConfig:
    meta_lr: float = 1e-3
    """Learning rate of the meta optimiser."""
    meta_optimizer: Literal["adam", "sgd"] = "adam"
    """``adam`` (default) or ``sgd`` (the paper's equation exactly)."""
    meta_updates: int = 2
    """M: meta updates per adaptation to one tool."""
    meta_fraction: float = 0.3
    """Share of each base batch drawn from the meta buffer during meta-training."""
    meta_capacity: int = 30000
    """Meta buffer capacity in transitions."""
    base_init_transitions: int = 1000
    """Transitions copied from the meta buffer into a fresh base buffer (Alg. 1 line 3)."""
    use_meta_buffer: bool = True
    """False for the ablation without a meta buffer."""

    def __post_init__(self):
        if self.meta_optimizer not in ("adam", "sgd"):
            raise ConfigError(f"unknown meta optimiser {self.meta_optimizer!r}: use 'adam' or 'sgd'")
        checks = {
            "reptile.meta_lr > 0": self.meta_lr > 0,
            "reptile.meta_updates >= 1": self.meta_updates >= 1,
            "reptile.meta_fraction in [0, 1]": 0 <= self.meta_fraction <= 1,
            "reptile.meta_capacity >= 1": self.meta_capacity >= 1,
            "reptile.base_init_transitions >= 0": self.base_init_transitions >= 0,
        }
        for rule, ok in checks.items():
            if not ok:
                raise ConfigError(f"{rule.split()[0]} must satisfy {rule}; see 'atla-ms train --help'")


def updates_for(new_transitions: int, replay_ratio: float, batch_size: int) -> int:
    """Gradient updates after collecting ``new_transitions`` (the authors' sample reuse)."""
    return max(1, int(replay_ratio * new_transitions / batch_size))


class Reptile:
    def __init__(self, sac: SAC, config: ReptileConfig = ReptileConfig(), seed: int = 0):
        self.sac, self.config = sac, config
        self.params = [p for m in sac.online_modules().values() for p in m.parameters()]
        optimizer = torch.optim.Adam if config.meta_optimizer == "adam" else torch.optim.SGD
        self.meta_opt = optimizer(self.params, lr=config.meta_lr)
        self.meta_buffer = ReplayBuffer(config.meta_capacity)
        self.base_buffer = ReplayBuffer(None)
        self.rng = np.random.default_rng(seed)
        self._theta: list[torch.Tensor] | None = None
        self._new_episodes: list[Episode] = []
        self._pending_transitions = 0
        self._updates_per_collection = 1
        self.meta_steps = 0

    # --- the algorithm's steps -------------------------------------------------------------

    def begin_tool(self) -> None:
        """Start adapting to the next tool: a fresh base buffer seeded with meta samples."""
        self.base_buffer.clear()
        self._new_episodes = []
        if self.config.use_meta_buffer and len(self.meta_buffer):
            for episode in self.meta_buffer.sample_episodes(self.config.base_init_transitions, self.rng):
                self.base_buffer.add(episode)

    def begin_adaptation(self) -> None:
        """Remember theta; base updates then move the live parameters to theta'."""
        self._theta = [p.detach().clone() for p in self.params]

    def add_episodes(self, episodes: list[Episode]) -> None:
        for episode in episodes:
            self.base_buffer.add(episode)
            self._new_episodes.append(episode)
            self._pending_transitions += len(episode)

    def base_update(self, n_updates: int | None = None) -> dict[str, float]:
        """SAC updates on the base buffer. By default as many as the replay ratio asks for the
        transitions added since the last base update; a pass without collection (m >= 1)
        repeats the count of the last pass that collected."""
        if n_updates is None:
            if self._pending_transitions:
                self._updates_per_collection = updates_for(
                    self._pending_transitions, self.sac.config.replay_ratio, self.sac.config.batch_size
                )
            n_updates = self._updates_per_collection
        self._pending_transitions = 0
        meta = self.meta_buffer if self.config.use_meta_buffer else None
        metrics: dict[str, float] = {}
        meta_samples = 0
        for _ in range(n_updates):
            batch = sample_mixed(
                self.base_buffer, meta, self.sac.config.batch_size, self.config.meta_fraction, self.rng
            )
            meta_samples += int(batch.from_meta.sum())
            metrics = self.sac.update(batch)
        metrics["meta/updates"] = n_updates
        metrics["meta/meta_sample_fraction"] = meta_samples / max(1, n_updates * self.sac.config.batch_size)
        return metrics

    def meta_update(self) -> dict[str, float]:
        """theta <- meta_opt(theta, pseudo-gradient theta - theta'); targets follow theta."""
        if self._theta is None:
            raise RuntimeError("meta_update() before begin_adaptation()")
        distance = 0.0
        with torch.no_grad():
            for p, theta in zip(self.params, self._theta):
                pseudo_grad = theta - p  # theta - theta'
                distance += float(pseudo_grad.pow(2).sum())
                p.copy_(theta)
                p.grad = pseudo_grad
        self.meta_opt.step()
        self.meta_opt.zero_grad(set_to_none=True)
        # Each adaptation starts from theta with targets equal to it.
        self.sac.sync_targets()
        self._theta = None
        self.meta_steps += 1
        return {"meta/step_norm": distance**0.5}

    def end_tool(self) -> None:
        """The episodes collected for this tool join the meta buffer (Alg. 1 line 14)."""
        if self.config.use_meta_buffer:
            for episode in self._new_episodes:
                self.meta_buffer.add(episode)
        self._new_episodes = []

    # --- state -----------------------------------------------------------------------------

    def state_dict(self) -> dict:
        return {
            "meta_opt": self.meta_opt.state_dict(),
            "meta_steps": self.meta_steps,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        self.meta_opt.load_state_dict(state["meta_opt"])
        self.meta_steps = int(state["meta_steps"])
        self.rng.bit_generator.state = state["rng"]
