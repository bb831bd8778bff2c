"""Language-conditioned SAC, the base learner (twin Q, target networks, fixed entropy
coefficient 0.01 as in the paper, optionally tuned automatically).

Gradient contract: the observation encoder and the language head are trained by the critic
loss only; the actor sees detached features (marked at the line that does it).
"""

from __future__ import annotations

import copy
import math
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace

import numpy as np
import torch
from torch.nn import functional as F

from atla_ms.errors import ConfigError
from atla_ms.learners.buffers import Batch, Episode, NonFiniteError
from atla_ms.learners.networks import ObsSpec, Policy, TwinCritic

DEFAULT_HIDDEN = 128
CQL_SAMPLES = 10
"""Actions drawn per state, from the policy and from a uniform, for the conservative penalty."""


@dataclass(frozen=True)
class SACConfig:
    gamma: float = 0.99
    """Discount factor."""
    lr: float = 3e-4
    """Adam learning rate of the base learner (actor and critic)."""
    batch_size: int = 128
    alpha: float = 0.01
    """Entropy coefficient (fixed unless ``auto_alpha``)."""
    auto_alpha: bool = False
    """Tune the entropy coefficient towards a target entropy of -|A|."""
    tau: float = 0.01
    """Soft-update rate of the target networks."""
    hidden: int | None = None
    """Width of the actor and critic heads; None: the method's (128, 256 for AT-XL)."""
    replay_ratio: float = 16.0
    """Sample reuse: updates per collection = max(1, int(ratio * new transitions / batch))."""
    actor_update_period: int = 1
    """Actor (and target) updates every this many critic updates."""

    def __post_init__(self):
        checks = {
            "sac.gamma in [0, 1]": 0 <= self.gamma <= 1,
            "sac.lr > 0": self.lr > 0,
            "sac.batch_size >= 1": self.batch_size >= 1,
            "sac.alpha > 0": self.alpha > 0,
            "sac.tau in (0, 1]": 0 < self.tau <= 1,
            "sac.hidden >= 1": self.hidden is None or self.hidden >= 1,
            "sac.replay_ratio > 0": self.replay_ratio > 0,
            "sac.actor_update_period >= 1": self.actor_update_period >= 1,
        }
        for rule, ok in checks.items():
            if not ok:
                raise ConfigError(f"{rule.split()[0]} must satisfy {rule}; see 'atla-ms train --help'")


def soft_update(targets: list[torch.Tensor], sources: list[torch.Tensor], tau: float) -> None:
    """target <- target + tau (source - target), all tensors in one call (per-tensor calls
    cost more than the arithmetic at these sizes)."""
    with torch.no_grad():
        torch._foreach_lerp_(targets, sources, tau)


@contextmanager
def _frozen(params: list[torch.Tensor]):
    """``params`` without gradients, then as they were: a backward pass through their module
    reaches its inputs without computing the gradients of its weights."""
    flags = [p.requires_grad for p in params]
    for p in params:
        p.requires_grad_(False)
    try:
        yield
    finally:
        for p, flag in zip(params, flags):
            p.requires_grad_(flag)


def hard_update(target: torch.nn.Module, source: torch.nn.Module) -> None:
    target.load_state_dict(source.state_dict())


def obs_to_torch(obs: dict[str, np.ndarray], device: str = "cpu") -> dict[str, torch.Tensor]:
    return {k: torch.as_tensor(v, device=device) for k, v in obs.items()}


def policy_action(
    policy: Policy,
    embeddings: torch.Tensor | None,
    obs: dict[str, np.ndarray],
    language_row: int,
    deterministic: bool = False,
    generator: torch.Generator | None = None,
) -> np.ndarray:
    """One action of ``policy`` for one observation; shared by the learner and rollout workers.
    Runs on the policy's device (a GPU learner acts on its GPU); ``generator`` lives there too."""
    device = next(policy.parameters()).device
    batch = {k: torch.as_tensor(v[None], device=device) for k, v in obs.items()}
    language = None if embeddings is None else embeddings[torch.tensor([language_row], device=embeddings.device)]
    return policy.act(batch, language, deterministic, generator)[0].cpu().numpy()


class SAC:
    def __init__(
        self,
        spec: ObsSpec,
        action_dim: int,
        embeddings: np.ndarray | None,
        config: SACConfig = SACConfig(),
        device: str = "cpu",
        seed: int = 0,
    ):
        """Networks are initialised from ``seed`` without touching torch's global RNG, and the
        updates' action noise comes from a generator of SAC's own (saved in its state)."""
        if config.hidden is None:  # no method decided: the paper's width
            config = replace(config, hidden=DEFAULT_HIDDEN)
        self.spec, self.action_dim, self.config, self.device = spec, action_dim, config, device
        self.generator = torch.Generator(device=device).manual_seed(seed)
        self.embeddings = (
            None if embeddings is None else torch.as_tensor(np.asarray(embeddings, np.float32), device=device)
        )
        embed_dim = None if embeddings is None else int(self.embeddings.shape[1])
        with torch.random.fork_rng(devices=[]):  # same seed, same weights; the caller's RNG untouched
            torch.default_generator.manual_seed(seed)  # parameters are made on the CPU, then moved
            self.policy = Policy(spec, embed_dim, action_dim, config.hidden).to(device)
            self.critic = TwinCritic(self.policy.encoder.out_dim, action_dim, config.hidden).to(device)
        self.target_encoder = copy.deepcopy(self.policy.encoder).requires_grad_(False)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        # Walked on every update, so listed once (loading a state copies into these tensors).
        self._critic_params = list(self.critic.parameters())
        self._target_params = [*self.target_encoder.parameters(), *self.target_critic.parameters()]
        self._online_params = [*self.policy.encoder.parameters(), *self.critic.parameters()]
        self._anchor: tuple[float, list[torch.Tensor]] | None = None
        self._actor_anchor: tuple[float, torch.nn.Module] | None = None
        self._conservative = 0.0
        self._calibrated = False
        self.reset_optimizers()
        self.log_alpha = torch.tensor(math.log(config.alpha), device=device, requires_grad=config.auto_alpha)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=config.lr) if config.auto_alpha else None
        self.updates = 0

    def reset_optimizers(self, fused: bool = True) -> None:
        """Fresh Adam optimisers (no moments) for the actor and the critic side. ``fused``: one
        call for all tensors (the same arithmetic; torch's default on the CPU steps them one by
        one). A checkpoint saved before this keeps its unfused setting when loaded."""
        lr, fused = self.config.lr, fused or None
        # The critic optimiser owns the encoder and language head: they learn from the critic loss only.
        critic_side = [*self.policy.encoder.parameters(), *self.critic.parameters()]
        self.critic_opt = torch.optim.Adam(critic_side, lr=lr, fused=fused)
        self.actor_opt = torch.optim.Adam(self.policy.actor.parameters(), lr=lr, fused=fused)

    def anchor_critic(self, weight: float) -> None:
        """From now on the critic loss adds ``weight`` x the squared distance of the critic side
        (encoder, language head, critics) from its present weights (L2-SP, for adaptation)."""
        self._anchor = (weight, [p.detach().clone() for p in self._online_params])

    def anchor_actor(self, weight: float) -> None:
        """From now on the actor loss adds ``weight`` x the squared distance of the actor's
        deterministic action from what the actor head as it is now would do on the same
        features (a trust region around the trained policy, for adaptation)."""
        self._actor_anchor = (weight, copy.deepcopy(self.policy.actor).requires_grad_(False))

    def make_conservative(self, weight: float, calibrated: bool = False) -> None:
        """From now on the critic loss adds ``weight`` x CQL's gap between a soft maximum of Q
        over actions (the policy's and uniform ones) and Q of the replayed actions: Q is pushed
        down where the data has not been, so the actor's gradient points towards what the new
        tool's episodes did rather than towards a trained critic's guesses (for adaptation).
        ``calibrated`` (Cal-QL): Q of the policy's actions enters the soft maximum no lower
        than the state's reference value (the batch's ``values``), so the penalty stops
        pushing where Q is already below what the episodes' own policy got from the state."""
        self._conservative = float(weight)
        self._calibrated = calibrated

    def discounted_returns(self, episode: Episode) -> np.ndarray:
        """For every step, the discounted return from it to the episode's end plus, unless it
        terminated, the critic's value of its last state under the deterministic action,
        discounted: what the TD targets treat as the value at a time limit (float32)."""
        tail = 0.0
        if not bool(episode.terminated[-1]):
            with torch.no_grad():
                last = self.policy.encoder.prepare(
                    obs_to_torch({k: v[-1:] for k, v in episode.obs.items()}, self.device)
                )
                language = self.language(episode.language[-1:])
                features = self.policy.encoder(last, language)
                action, _ = self.policy.actor(features, deterministic=True)
                tail = float(torch.min(*self.critic(features, action)))
        returns, running = np.zeros(len(episode), np.float64), tail
        for t in reversed(range(len(episode))):
            running = float(episode.rewards[t]) + self.config.gamma * running
            returns[t] = running
        return returns.astype(np.float32)

    def _conservative_gap(
        self, features: torch.Tensor, actions: torch.Tensor, values: np.ndarray | None = None
    ) -> torch.Tensor:
        """CQL(H)'s penalty, estimated with importance-weighted samples: for each critic,
        logsumexp over ``CQL_SAMPLES`` uniform and as many policy actions per state (each less
        its log density) minus Q of the batch's own action, averaged over the batch. It reads
        detached features: it shapes Q over actions, and the encoder it would otherwise train
        is the actor's input too. ``values`` (calibrated): each state's floor for Q of the
        policy's actions (NaN: none)."""
        features = features.detach()
        n, rows, dim = CQL_SAMPLES, features.shape[0], self.action_dim
        repeated = features.repeat_interleave(n, dim=0)
        with torch.no_grad():
            policy_actions, policy_log_prob = self.policy.actor(repeated, generator=self.generator)
            uniform = torch.rand(rows * n, dim, device=self.device, generator=self.generator) * 2 - 1
        log_density = torch.cat(  # each state's n uniform draws, then its n policy draws
            [torch.full((rows, n), -dim * math.log(2.0), device=self.device), policy_log_prob.view(rows, n)], dim=1
        )
        sampled = torch.cat([uniform.view(rows, n, dim), policy_actions.view(rows, n, dim)], dim=1)
        q_sampled = self.critic(features.repeat_interleave(2 * n, dim=0), sampled.view(rows * 2 * n, dim))
        floor = None
        if values is not None:
            floor = torch.as_tensor(values, device=self.device).nan_to_num(-math.inf).view(rows, 1)
        gap = torch.zeros((), device=self.device)
        for q_all, q in zip(q_sampled, self.critic(features, actions)):
            q_all = q_all.view(rows, 2 * n)
            if floor is not None:  # Cal-QL: the policy's actions only; uniform ones stay as they are
                q_all = torch.cat([q_all[:, :n], torch.maximum(q_all[:, n:], floor)], dim=1)
            gap = gap + (torch.logsumexp(q_all - log_density, dim=1) - math.log(2 * n) - q).mean()
        return gap

    def set_lr(self, lr: float, actor_only: bool = False) -> None:
        """The actor's (and, unless ``actor_only``, the critic's) learning rate from now on,
        their moments kept."""
        for optimizer in (self.actor_opt,) if actor_only else (self.critic_opt, self.actor_opt):
            for group in optimizer.param_groups:
                group["lr"] = lr

    @property
    def actor_lr(self) -> float:
        return float(self.actor_opt.param_groups[0]["lr"])

    # --- modules ---------------------------------------------------------------------------

    def online_modules(self) -> dict[str, torch.nn.Module]:
        """The networks Reptile meta-learns (targets follow them, optimisers are separate)."""
        return {"encoder": self.policy.encoder, "actor": self.policy.actor, "critic": self.critic}

    def sync_targets(self) -> None:
        hard_update(self.target_encoder, self.policy.encoder)
        hard_update(self.target_critic, self.critic)

    def follow_targets(self) -> None:
        """The target encoder and critics one ``tau`` step towards the online ones."""
        soft_update(self._target_params, self._online_params, self.config.tau)

    def language(self, rows: np.ndarray | torch.Tensor) -> torch.Tensor | None:
        if self.embeddings is None:
            return None
        return self.embeddings[torch.as_tensor(rows, device=self.device, dtype=torch.long)]

    @property
    def alpha(self) -> torch.Tensor:
        return self.log_alpha.exp().detach()

    # --- acting ----------------------------------------------------------------------------

    def act(
        self,
        obs: dict[str, np.ndarray],
        language_row: int,
        deterministic: bool = False,
        generator: torch.Generator | None = None,
    ) -> np.ndarray:
        """One action for one observation (numpy in, numpy out)."""
        return policy_action(self.policy, self.embeddings, obs, language_row, deterministic, generator)

    # --- learning --------------------------------------------------------------------------

    def update(self, batch: Batch, actor: bool = True, critic: bool = True) -> dict[str, float]:
        """One critic update and, every ``actor_update_period``, one actor update. ``actor``
        False: the actor head and the entropy coefficient wait; the targets still follow.
        ``critic`` False: the critic side (encoder, language head, critics) stays as it is and
        the actor learns on it (an adaptation variant)."""
        if critic:
            features, metrics = self.critic_step(batch)
        else:
            with torch.no_grad():
                obs = self.policy.encoder.prepare(obs_to_torch(batch.obs, self.device))
                features, metrics = self.policy.encoder(obs, self.language(batch.language)), {}
        self.updates += 1
        if self.updates % self.config.actor_update_period == 0:
            if actor:
                metrics.update(self.actor_step(features))
            else:
                self.follow_targets()
        metrics["losses/alpha"] = float(self.alpha)
        return metrics

    def critic_step(self, batch: Batch) -> tuple[torch.Tensor, dict[str, float]]:
        """Critic loss -> encoder, language head and critics. Returns the batch's features."""
        cfg = self.config
        prepare = self.policy.encoder.prepare  # images converted once, read by both encoders
        obs, next_obs = (
            prepare(obs_to_torch(batch.obs, self.device)),
            prepare(obs_to_torch(batch.next_obs, self.device)),
        )
        actions = torch.as_tensor(batch.actions, device=self.device)
        rewards = torch.as_tensor(batch.rewards, device=self.device)
        not_done = 1.0 - torch.as_tensor(batch.terminated, device=self.device)  # truncation still bootstraps
        language = self.language(batch.language)
        with torch.no_grad():
            next_action, next_log_prob = self.policy.actor(
                self.policy.encoder(next_obs, language), generator=self.generator
            )
            tq1, tq2 = self.target_critic(self.target_encoder(next_obs, language), next_action)
            target = rewards + cfg.gamma * not_done * (torch.min(tq1, tq2) - self.alpha * next_log_prob)
        features = self.policy.encoder(obs, language)
        q1, q2 = self.critic(features, actions)
        critic_loss = F.mse_loss(q1, target) + F.mse_loss(q2, target)
        if self._anchor is not None:
            weight, anchor = self._anchor
            critic_loss = critic_loss + weight * sum(((p - a) ** 2).sum() for p, a in zip(self._online_params, anchor))
        metrics = {}
        if self._conservative:
            gap = self._conservative_gap(features, actions, batch.values if self._calibrated else None)
            critic_loss = critic_loss + self._conservative * gap
            metrics["losses/conservative_gap"] = float(gap.detach())
        self._check(critic_loss, "critic loss")
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()
        metrics.update({"losses/critic": float(critic_loss.detach()), "losses/q_mean": float(q1.detach().mean())})
        return features, metrics

    def actor_step(self, features: torch.Tensor) -> dict[str, float]:
        """Actor loss -> actor head only (and the entropy coefficient when tuned)."""
        detached = features.detach()  # gradient contract: the actor never trains the encoder or language head
        action, log_prob = self.policy.actor(detached, generator=self.generator)
        with _frozen(self._critic_params):  # the critic's own gradients here would be thrown away: skip them
            q1, q2 = self.critic(detached, action)
            actor_loss = (self.alpha * log_prob - torch.min(q1, q2)).mean()
            if self._actor_anchor is not None:
                weight, anchor = self._actor_anchor
                with torch.no_grad():
                    held, _ = anchor(detached, deterministic=True)
                mine, _ = self.policy.actor(detached, deterministic=True)
                actor_loss = actor_loss + weight * (mine - held).pow(2).sum(-1).mean()
            self._check(actor_loss, "actor loss")
            self.actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward()
        self.actor_opt.step()
        if self.alpha_opt is not None:
            alpha_loss = -(self.log_alpha * (log_prob.detach() - self.action_dim).mean())
            self.alpha_opt.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_opt.step()
        self.follow_targets()
        return {"losses/actor": float(actor_loss.detach()), "losses/entropy": float(-log_prob.detach().mean())}

    @staticmethod
    def _check(loss: torch.Tensor, what: str) -> None:
        if not torch.isfinite(loss):
            raise NonFiniteError(
                f"{what} became {float(loss)}: check the observations and rewards of the replayed data"
            )

    # --- state -----------------------------------------------------------------------------

    def state_dict(self) -> dict:
        return {
            "policy": self.policy.state_dict(),
            "critic": self.critic.state_dict(),
            "target_encoder": self.target_encoder.state_dict(),
            "target_critic": self.target_critic.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "alpha_opt": None if self.alpha_opt is None else self.alpha_opt.state_dict(),
            "updates": self.updates,
            "generator": self.generator.get_state(),
            "config": asdict(self.config),
        }

    def load_state_dict(self, state: dict) -> None:
        """Copies ``state``: torch optimizers keep the tensors they are given, and later steps
        would change them in place (one state adapted to several tools must stay intact)."""
        state = copy.deepcopy(state)
        self._anchor = self._actor_anchor = None  # they held the weights being replaced
        self.policy.load_state_dict(state["policy"])
        self.critic.load_state_dict(state["critic"])
        self.target_encoder.load_state_dict(state["target_encoder"])
        self.target_critic.load_state_dict(state["target_critic"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        if self.alpha_opt is not None and state["alpha_opt"] is not None:
            self.alpha_opt.load_state_dict(state["alpha_opt"])
        self.updates = int(state["updates"])
        if "generator" in state:  # checkpoints of the first cut drew from torch's global RNG
            self.generator.set_state(state["generator"])
