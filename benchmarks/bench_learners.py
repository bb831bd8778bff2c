"""Learner benchmarks: SAC updates/s against a bare forward+backward of the same networks,
replay buffer insert/sample throughput, and memory per stored rgb transition.

Targets (issue): update overhead ratio >= 0.9; memory <= 1.1x the raw image bytes.
"""

from __future__ import annotations

import time

import numpy as np
import torch
from torch.nn import functional as F

from atla_ms.learners.buffers import Episode, ReplayBuffer, sample_mixed
from atla_ms.learners.networks import ObsSpec
from atla_ms.learners.sac import SAC, obs_to_torch
from benchmarks.common import Figure

VIEWS = ("overhead", "side")


def _episode(spec: ObsSpec, length: int, rng: np.random.Generator) -> Episode:
    if spec.kind == "state":
        obs = {"state": rng.standard_normal((length + 1, spec.state_dim)).astype(np.float32)}
    else:
        obs = {v: rng.integers(0, 255, (length + 1, 128, 128, 3), dtype=np.uint8) for v in spec.views}
    return Episode(
        obs,
        rng.uniform(-1, 1, (length, 4)).astype(np.float32),
        rng.standard_normal(length).astype(np.float32),
        np.zeros(length, bool),
        np.r_[np.zeros(length - 1, bool), True],
        rng.integers(0, 100, length),
    )


def _bare_step(sac: SAC, batch) -> None:
    """The same forward and backward passes and optimiser steps, on tensors already staged."""
    obs, next_obs, actions, rewards, language = batch
    obs, next_obs = sac.policy.encoder.prepare(obs), sac.policy.encoder.prepare(next_obs)  # as SAC does
    with torch.no_grad():
        a2, lp2 = sac.policy.actor(sac.policy.encoder(next_obs, language))
        t1, t2 = sac.target_critic(sac.target_encoder(next_obs, language), a2)
        target = rewards + 0.99 * (torch.min(t1, t2) - 0.01 * lp2)
    features = sac.policy.encoder(obs, language)
    q1, q2 = sac.critic(features, actions)
    loss = F.mse_loss(q1, target) + F.mse_loss(q2, target)
    sac.critic_opt.zero_grad()
    loss.backward()
    sac.critic_opt.step()
    a, lp = sac.policy.actor(features.detach())
    aq1, aq2 = sac.critic(features.detach(), a)
    actor_loss = (0.01 * lp - torch.min(aq1, aq2)).mean()
    sac.actor_opt.zero_grad()
    actor_loss.backward()
    sac.actor_opt.step()


def bench_updates(spec: ObsSpec, label: str, steps: int) -> Figure:
    rng = np.random.default_rng(0)
    sac = SAC(spec, 4, rng.standard_normal((100, 384)).astype(np.float32))
    buffer = ReplayBuffer()
    for _ in range(8):
        buffer.add(_episode(spec, 25, rng))
    staged = sample_mixed(buffer, None, 128, 0.0, rng)
    tensors = (
        obs_to_torch(staged.obs),
        obs_to_torch(staged.next_obs),
        torch.as_tensor(staged.actions),
        torch.as_tensor(staged.rewards),
        sac.language(staged.language),
    )
    _bare_step(sac, tensors)
    sac.update(sample_mixed(buffer, None, 128, 0.0, rng))
    bare = ours = 0.0
    for _ in range(3):  # interleaved rounds, best of each
        start = time.perf_counter()
        for _ in range(steps):
            _bare_step(sac, tensors)
        bare = max(bare, steps / (time.perf_counter() - start))
        start = time.perf_counter()
        for _ in range(steps):
            sac.update(sample_mixed(buffer, None, 128, 0.0, rng))
        ours = max(ours, steps / (time.perf_counter() - start))
    return Figure(f"SAC updates/s, {label} (sampling + update vs bare fwd+bwd)", ours, bare, "updates/s", target=0.9)


def bench_buffer(episodes: int) -> list[Figure]:
    """Baselines: a flat preallocated frame array (what a ring buffer would copy into and
    fancy-index from)."""
    rng = np.random.default_rng(0)
    spec = ObsSpec("rgb", views=VIEWS)
    data = [_episode(spec, 40, rng) for _ in range(episodes)]
    buffer = ReplayBuffer()
    start = time.perf_counter()
    for e in data:
        buffer.add(e)
    insert = len(buffer) / (time.perf_counter() - start)
    frames = {v: np.empty((sum(len(e.obs[v]) for e in data), 128, 128, 3), np.uint8) for v in VIEWS}
    start = time.perf_counter()
    offset = 0
    for e in data:
        for v in VIEWS:
            frames[v][offset : offset + len(e.obs[v])] = e.obs[v]
        offset += len(e.obs[VIEWS[0]])
    copy_rate = len(buffer) / (time.perf_counter() - start)
    start = time.perf_counter()
    for _ in range(20):
        sample_mixed(buffer, None, 128, 0.0, rng)
    sample = 20 * 128 / (time.perf_counter() - start)
    start = time.perf_counter()
    for _ in range(20):
        idx = rng.integers(0, offset - 1, 128)
        _ = {v: (frames[v][idx], frames[v][idx + 1]) for v in VIEWS}
    flat_sample = 20 * 128 / (time.perf_counter() - start)
    raw = 2 * 128 * 128 * 3
    return [
        Figure("rgb buffer insert, transitions/s (vs copy into a flat array)", insert, copy_rate, "trans/s"),
        Figure("rgb buffer sample, transitions/s (vs flat-array indexing)", sample, flat_sample, "trans/s"),
        Figure(
            "memory per stored rgb transition vs raw image bytes",
            buffer.nbytes() / len(buffer),
            raw,
            "bytes",
            higher_is_better=False,
            target=1.1,
        ),
    ]


def run(quick: bool = False) -> list[Figure]:
    torch.set_num_threads(1)
    steps = 10 if quick else 40
    return [
        bench_updates(ObsSpec("state", state_dim=43), "state net", steps * 5),
        bench_updates(ObsSpec("rgb", views=VIEWS), "rgb net (2 views)", steps),
        *bench_buffer(10 if quick else 40),
    ]
