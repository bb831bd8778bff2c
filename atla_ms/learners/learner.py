"""The learning side of a run: SAC plus Reptile (meta methods) or the multi-task replay
buffer (baselines), their state and the weights they publish. Test-time adaptation (Alg. 2)
uses the same class: built from a checkpoint's SAC with ``adapt_from``, it updates on a
fresh buffer of the new tool's episodes only, through :meth:`Learner.add_and_update`.

Plain Python with no Ray inside: the in-process driver calls it directly, the Ray runtime
wraps it in an actor with the same methods. What crosses a process boundary is small:
episodes in, metrics and a versioned flat weight vector out.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import torch

from atla_ms.learners.buffers import Episode, ReplayBuffer, sample_mixed
from atla_ms.learners.checkpoint import load_buffer, save_buffer
from atla_ms.learners.methods import MethodSpec
from atla_ms.learners.networks import ObsSpec
from atla_ms.learners.reptile import Reptile, ReptileConfig, updates_for
from atla_ms.learners.sac import SAC, SACConfig


class Learner:
    def __init__(
        self,
        spec: ObsSpec,
        action_dim: int,
        embeddings: np.ndarray | None,
        method: MethodSpec,
        sac: SACConfig,
        reptile: ReptileConfig,
        multitask_capacity: int,
        seed: int,
        torch_threads: int = 1,
        adapt_from: dict | None = None,
    ):
        torch.set_num_threads(torch_threads)
        torch.manual_seed(seed)  # before any network is built: same seed, same weights
        self.method = method
        self.sac = SAC(spec, action_dim, embeddings, SACConfig(**{**asdict(sac), "hidden": method.hidden}))
        adapting = adapt_from is not None
        if adapting:  # Alg. 2: the trained SAC, an unbounded buffer of the new tool's episodes, no meta samples
            self.sac.load_state_dict(adapt_from)
        meta = method.meta and not adapting
        self.reptile = Reptile(self.sac, reptile, seed=seed) if meta else None
        self.buffer = None if meta else ReplayBuffer(None if adapting else multitask_capacity)
        self.replay_ratio = reptile.replay_ratio
        self.rng = np.random.default_rng(seed)
        self.version = 0
        """Bumped by every change of the weights; workers refetch when theirs is older."""

    # --- meta-learning (Alg. 1) --------------------------------------------------------------

    def begin_tool(self, tool: str) -> None:
        self.reptile.begin_tool(tool)

    def begin_adaptation(self) -> None:
        self.reptile.begin_adaptation()

    def add_episodes(self, episodes: list[Episode]) -> int:
        self.reptile.add_episodes(episodes)
        return sum(len(e) for e in episodes)

    def base_update(self) -> dict[str, float]:
        self.version += 1
        return self.reptile.base_update()

    def meta_update(self) -> dict[str, float]:
        self.version += 1
        return self.reptile.meta_update()

    def end_tool(self) -> None:
        self.reptile.end_tool()

    # --- multi-task baselines ----------------------------------------------------------------

    def add_and_update(self, episodes: list[Episode]) -> dict[str, float]:
        """Add a collection round to the buffer and do the replay ratio's updates."""
        for e in episodes:
            self.buffer.add(e)
        metrics: dict[str, float] = {}
        for _ in range(updates_for(sum(len(e) for e in episodes), self.replay_ratio, self.sac.config.batch_size)):
            metrics = self.sac.update(sample_mixed(self.buffer, None, self.sac.config.batch_size, 0.0, self.rng))
        self.version += 1
        return metrics

    # --- weights and state -------------------------------------------------------------------

    def weights(self) -> tuple[int, np.ndarray]:
        return self.version, self.sac.policy.flat_weights()

    @property
    def updates(self) -> int:
        return self.sac.updates

    def state(self) -> dict:
        return {
            "sac": self.sac.state_dict(),
            "reptile": None if self.reptile is None else self.reptile.state_dict(),
            "rng": self.rng.bit_generator.state,
            "version": self.version,
        }

    def load_state(self, state: dict) -> None:
        self.sac.load_state_dict(state["sac"])
        if self.reptile is not None:
            self.reptile.load_state_dict(state["reptile"])
        self.rng.bit_generator.state = state["rng"]
        self.version = int(state["version"])

    def _persistent_buffer(self) -> ReplayBuffer:
        return self.reptile.meta_buffer if self.reptile is not None else self.buffer

    def save_buffer(self, path) -> None:
        save_buffer(path, self._persistent_buffer())

    def load_buffer(self, path) -> None:
        load_buffer(path, self._persistent_buffer())

    def buffer_sizes(self) -> dict[str, int]:
        if self.reptile is not None:
            return {"meta": len(self.reptile.meta_buffer), "base": len(self.reptile.base_buffer)}
        return {"replay": len(self.buffer)}

    def parameter_counts(self) -> dict[str, int]:
        from atla_ms.learners.networks import count_parameters

        policy, critic = count_parameters(self.sac.policy), count_parameters(self.sac.critic)
        return {"policy": policy, "critic": critic, "total": policy + critic}
