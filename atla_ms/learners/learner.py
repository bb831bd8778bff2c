"""The learning side of a run, in one of three explicit modes:

- ``META``: SAC wrapped by Reptile (Alg. 1): ``begin_tool``, ``begin_adaptation``,
  ``add_episodes``, ``base_update``, ``meta_update``, ``end_tool``.
- ``MULTITASK``: the baselines' SAC on one replay buffer of every tool: ``add_and_update``.
- ``ADAPTING``: Alg. 2 from a trained SAC state, on a fresh unbounded buffer of the new
  tool's episodes (and, with the options that read it, the run's training replay):
  ``add_and_update``.

A step that does not belong to the learner's mode is refused with a message that names both.
Plain Python with no Ray inside: the in-process driver calls it directly; the Ray runtime
serves a subclass of it as the learner actor (:mod:`atla_ms.runtime.learner_actor`), so both
have the same methods. What crosses a process boundary is small: a :class:`LearnerSpec`,
episodes in, metrics and a versioned flat weight vector out.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace
from enum import StrEnum
from pathlib import Path

import numpy as np

from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.buffer_store import BufferStore
from atla_ms.learners.buffers import Episode, ReplayBuffer, sample_mixed
from atla_ms.learners.checkpoint import load_legacy_buffer
from atla_ms.learners.networks import ObsSpec, count_parameters
from atla_ms.learners.reptile import Reptile, ReptileConfig, updates_for
from atla_ms.learners.sac import SAC, SACConfig


class Mode(StrEnum):
    META = "meta"
    MULTITASK = "multi-task"
    ADAPTING = "adapting"


@dataclass(frozen=True)
class LearnerSpec:
    """Everything a :class:`Learner` is built from (a :class:`~atla_ms.learners.run.Run`
    makes it with ``run.learner_spec(seed)``); picklable, so it travels to a learner actor."""

    obs: ObsSpec
    action_dim: int
    embeddings: np.ndarray | None
    """The run's embedding table (rows x dim), or None for methods without language."""
    meta: bool
    """Whether the method meta-learns (its training mode is META, else MULTITASK)."""
    sac: SACConfig
    """With the head width resolved."""
    reptile: ReptileConfig
    multitask_capacity: int
    seed: int

    @property
    def training_mode(self) -> Mode:
        return Mode.META if self.meta else Mode.MULTITASK


class Learner:
    def __init__(
        self,
        spec: LearnerSpec,
        mode: Mode,
        sac_state: dict | None = None,
        adaptation: AdaptationOptions = AdaptationOptions(),
        prior: ReplayBuffer | None = None,
    ):
        """``sac_state``: the trained SAC to adapt (ADAPTING mode only), with ``adaptation``'s
        variant of Alg. 2 and, where the variant reads it, ``prior``: the run's training
        replay. Networks are built from ``spec.seed`` without touching torch's global RNG or
        thread count."""
        if (mode is Mode.ADAPTING) != (sac_state is not None):
            raise ValueError("an ADAPTING learner needs the trained sac_state, and only it takes one")
        if mode is not Mode.ADAPTING and mode is not spec.training_mode:
            raise ValueError(f"this method trains in {spec.training_mode.value} mode, not {mode.value}")
        if adaptation.needs_prior and mode is Mode.ADAPTING and prior is None:
            raise ValueError("these adaptation options read the run's training replay: pass it as prior")
        self.mode = mode
        self.sac = SAC(spec.obs, spec.action_dim, spec.embeddings, spec.sac, seed=spec.seed)
        if sac_state is not None:
            self.sac.load_state_dict(sac_state)
            self.sac.generator.manual_seed(spec.seed)  # each adaptation's update noise from its own seed
            if adaptation.fresh_optimizers:
                self.sac.reset_optimizers()
            if adaptation.lr is not None:
                self.sac.set_lr(adaptation.lr)
            if adaptation.critic_anchor:
                self.sac.anchor_critic(adaptation.critic_anchor)
            if adaptation.actor_anchor:
                self.sac.anchor_actor(adaptation.actor_anchor)
            if adaptation.conservative_critic:
                self.sac.make_conservative(adaptation.conservative_critic, adaptation.calibrated_critic)
            if adaptation.freeze_encoder:
                self.sac.policy.encoder.requires_grad_(False)  # Adam skips parameters without a gradient
        self.adaptation = adaptation
        self.reptile = Reptile(self.sac, spec.reptile, seed=spec.seed) if mode is Mode.META else None
        self.buffer = {
            Mode.META: None,
            Mode.MULTITASK: ReplayBuffer(spec.multitask_capacity),
            Mode.ADAPTING: ReplayBuffer(None),  # Alg. 2: the new tool's episodes only (but a prefill)
        }[mode]
        self.prior = prior if mode is Mode.ADAPTING else None
        self.rng = np.random.default_rng(spec.seed)
        self.collected = 0
        """Transitions of the new tool collected so far (adapting)."""
        self.rounds = 0
        """Rounds of the new tool's episodes added so far (adapting)."""
        self.owed_updates = 0
        """Updates a warm-up that catches up has still to make."""
        self.actor_rounds = 0
        """Rounds in which the actor has learnt so far (adapting)."""
        self.actor_lr = self.sac.actor_lr
        """The actor's full learning rate, which a warm-up rises to (adapting)."""
        self.best_round: tuple[int, float, dict] | None = None
        """(rounds collected before it, its exploration return, the SAC state that collected
        it) of the best round so far: the weights ``keep_best_round`` ends with (adapting)."""
        if mode is Mode.ADAPTING and adaptation.prefill_transitions:
            for episode in prior.sample_episodes(adaptation.prefill_transitions, self.rng):
                self.buffer.add(episode)  # Alg. 1's base buffer starts so, line 3
        self.version = 0
        """Bumped by every change of the weights; workers refetch when theirs is older."""

    def _require(self, mode: Mode, step: str) -> None:
        if self.mode is not mode:
            raise RuntimeError(f"{step}() is a {mode.value} step; this learner is in {self.mode.value} mode")

    # --- meta-learning (Alg. 1) --------------------------------------------------------------

    def begin_tool(self) -> None:
        self._require(Mode.META, "begin_tool")
        self.reptile.begin_tool()

    def begin_adaptation(self) -> None:
        self._require(Mode.META, "begin_adaptation")
        self.reptile.begin_adaptation()

    def add_episodes(self, episodes: list[Episode]) -> int:
        self._require(Mode.META, "add_episodes")
        self.reptile.add_episodes(episodes)
        return sum(len(e) for e in episodes)

    def base_update(self) -> dict[str, float]:
        self._require(Mode.META, "base_update")
        self.version += 1
        return self.reptile.base_update()

    def meta_update(self) -> dict[str, float]:
        self._require(Mode.META, "meta_update")
        self.version += 1
        return self.reptile.meta_update()

    def end_tool(self) -> None:
        self._require(Mode.META, "end_tool")
        self.reptile.end_tool()

    # --- multi-task baselines and adaptation (Alg. 2) ------------------------------------------

    def add_and_update(self, episodes: list[Episode]) -> dict[str, float]:
        """Add a collection round to the buffer and do the replay ratio's updates (adapting:
        as the adaptation options say, :meth:`_adaptation_updates`)."""
        if self.mode is Mode.META:
            raise RuntimeError("add_and_update() is a multi-task or adapting step; this learner is in meta mode")
        if self.mode is Mode.ADAPTING and self.adaptation.keep_best_round:
            self._remember_if_best(float(np.mean([e.episode_return for e in episodes])))
        if self.mode is Mode.ADAPTING and self.adaptation.calibrated_critic:  # values as the episodes arrive
            episodes = [replace(e, values=self.sac.discounted_returns(e)) for e in episodes]
        for e in episodes:
            self.buffer.add(e)
        config = self.sac.config
        ratio = (self.adaptation.replay_ratio if self.mode is Mode.ADAPTING else None) or config.replay_ratio
        updates = updates_for(sum(len(e) for e in episodes), ratio, config.batch_size)
        if self.mode is Mode.ADAPTING:
            return self._adaptation_updates(sum(len(e) for e in episodes), updates)
        metrics: dict[str, float] = {}
        for _ in range(updates):
            metrics = self.sac.update(sample_mixed(self.buffer, None, config.batch_size, 0.0, self.rng))
        self.version += 1
        return metrics

    def _adaptation_updates(self, new_transitions: int, updates: int) -> dict[str, float]:
        """Alg. 2's updates for a round, changed as the options say. Counts of transitions are
        the new tool's own (a prefill from the prior replay does not count)."""
        options, config = self.adaptation, self.sac.config
        for _ in range(options.critic_refit_updates if not self.collected else 0):
            batch = sample_mixed(self.prior, None, config.batch_size, 0.0, self.rng)
            self.sac.update(batch, actor=False)  # the critic evaluates the actor as it is; targets follow
        self.collected += new_transitions
        self.rounds += 1
        self.owed_updates += updates
        if self.collected < options.warmup_transitions:
            if not options.warmup_catch_up:
                self.owed_updates = 0
            return {}  # still warming up: the weights stay as they are
        actor = (
            options.learn != "critic"
            and self.collected >= options.critic_first_transitions
            and self.rounds > options.critic_first_rounds
        )
        critic = options.learn != "actor"
        warmup = actor and self.actor_rounds < options.actor_warmup_rounds
        metrics: dict[str, float] = {}
        for i in range(self.owed_updates):
            if warmup:  # linear over the warm-up's rounds, each taken as long as this one
                done = (self.actor_rounds * self.owed_updates + i + 1) / (
                    options.actor_warmup_rounds * self.owed_updates
                )
                self.sac.set_lr(self.actor_lr * done, actor_only=True)
            batch = sample_mixed(self.buffer, self.prior, config.batch_size, options.prior_fraction, self.rng)
            metrics = self.sac.update(batch, actor=actor, critic=critic)
        if warmup:
            self.sac.set_lr(self.actor_lr, actor_only=True)
        self.actor_rounds += actor
        self.owed_updates = 0
        self.version += 1
        return metrics

    def _remember_if_best(self, score: float) -> None:
        """Keep a copy of the weights that collected this round if it scored highest so far."""
        if self.best_round is None or score > self.best_round[1]:
            self.best_round = (self.rounds, score, copy.deepcopy(self.sac.state_dict()))

    def end_adaptation(self) -> int | None:
        """After the last round: with ``keep_best_round``, load the weights whose round scored
        highest and return how many rounds were collected before that one (0: the trained
        weights; None: the last weights stay)."""
        self._require(Mode.ADAPTING, "end_adaptation")
        if not self.adaptation.keep_best_round or self.best_round is None:
            return None
        rounds, _, state = self.best_round
        self.sac.load_state_dict(state)
        self.version += 1  # the workers fetch the kept weights
        return rounds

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

    def persistent_buffer(self) -> ReplayBuffer:
        """What a resumed run needs again: the meta buffer, or the multi-task replay."""
        return self.reptile.meta_buffer if self.reptile is not None else self.buffer

    def save_buffer(self, folder, previous: dict | None = None) -> dict:
        """Write the episodes added since ``previous`` (a manifest) into the buffer folder;
        returns the new manifest, for the checkpoint to hold before :meth:`commit_buffer`."""
        return BufferStore(folder).save(self.persistent_buffer(), previous)

    def commit_buffer(self, folder, manifest: dict) -> None:
        BufferStore(folder).commit(manifest)

    def load_buffer(self, path, manifest: dict | None = None) -> None:
        """From a buffer folder (``manifest``: the checkpoint's), or a first-cut ``buffer.npz``."""
        if Path(path).suffix == ".npz":
            load_legacy_buffer(path, self.persistent_buffer())
        else:
            BufferStore(path).load(self.persistent_buffer(), manifest)

    def buffer_sizes(self) -> dict[str, int]:
        if self.reptile is not None:
            return {"meta": len(self.reptile.meta_buffer), "base": len(self.reptile.base_buffer)}
        return {"replay": len(self.buffer)}

    def parameter_counts(self) -> dict[str, int]:
        policy, critic = count_parameters(self.sac.policy), count_parameters(self.sac.critic)
        return {"policy": policy, "critic": critic, "total": policy + critic}
