"""Why adaptation does or does not learn: two measurements on trained runs, each an
``atla-ms report`` subcommand (docs/results/findings.md quotes them).

- :func:`inner_loop` reads a meta-learner's saved replay, where each visit of a training
  tool left its B collections in order, and compares the returns of the visit's first
  collection (the meta-learned start) with its last (after the inner loop's updates, with
  the meta buffer's prefill and mix): does meta-training's own adaptation improve?
- :func:`critic_calibration` asks a run's critic what it expects of the state-actions of a
  tool's first exploration episodes and holds that against what the episodes returned,
  before and after one adaptation round.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from atla_ms.errors import EvaluationError
from atla_ms.eval.curves import paper_units
from atla_ms.eval.statistics import signed_mean
from atla_ms.learners.ablations import label, trained_ablations
from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.buffers import Episode
from atla_ms.learners.learner import Learner, Mode
from atla_ms.learners.rollout import draw_seed
from atla_ms.learners.run import Run
from atla_ms.learners.sac import obs_to_torch


@dataclass(frozen=True)
class Visit:
    tool: str
    number: int
    """The visit's place in training (0: the first iteration)."""
    returns: list[float]
    """Mean return of each of its B collections, in order, in the paper's units."""


def visits(run: Run) -> list[Visit]:
    """The complete tool visits in a meta-learner's saved replay (the meta buffer keeps every
    visit's episodes in the order they were collected; the oldest may be cut by its capacity)."""
    if not run.method.meta:
        raise EvaluationError(f"{run.run_dir} is {run.method.name}, which has no tool visits: give meta-learners")
    replay = run.saved_replay()
    episodes = list(replay.episodes)
    per_visit = run.config.base_iterations * run.config.episodes_per_collect
    first = replay.added - len(episodes)  # the global number of the oldest kept episode
    scale = paper_units(run.config.task)
    out = []
    for start in range((-first) % per_visit, len(episodes) - per_visit + 1, per_visit):
        chunk = episodes[start : start + per_visit]
        if len({e.tool for e in chunk}) != 1:
            raise EvaluationError(f"{run.run_dir}: a visit of its replay mixes tools; is it a meta-learner's buffer?")
        size = run.config.episodes_per_collect
        returns = [
            scale * float(np.mean([e.episode_return for e in chunk[i : i + size]])) for i in range(0, per_visit, size)
        ]
        out.append(Visit(chunk[0].tool, (first + start) // per_visit, returns))
    if not out:
        raise EvaluationError(f"{run.run_dir} saved no complete tool visit (trained with save_buffers off?)")
    return out


def inner_loop(runs: list[Run]) -> str:
    """Per run and per method over its runs: the first and last collection's mean return over the visits, their
    paired difference (95% interval over visits, visits resampled within tools) and how many
    visits end above their start."""
    rows = [
        "| run | visits | first collection | last collection | last - first (paired) | visits that end higher |",
        "|---|---|---|---|---|---|",
    ]
    by_row: dict[str, dict[tuple[str, int], float]] = {}
    for run in runs:
        found = visits(run)
        diffs = {(v.tool, v.number): v.returns[-1] - v.returns[0] for v in found}
        first, last = np.mean([v.returns[0] for v in found]), np.mean([v.returns[-1] for v in found])
        higher = sum(d > 0 for d in diffs.values())
        rows.append(
            f"| {run.run_dir.name} | {len(found)} | {first:.2f} | {last:.2f} | {signed_mean(diffs)} "
            f"| {higher}/{len(found)} |"
        )
        name = label(run.config.method, trained_ablations(run.config))
        by_row.setdefault(name, {}).update({(f"{run.config.seed}:{k[0]}", k[1]): d for k, d in diffs.items()})
    for name, diffs in by_row.items():
        higher = sum(d > 0 for d in diffs.values())
        rows.append(f"| **{name}, all runs** | {len(diffs)} | | | {signed_mean(diffs)} | {higher}/{len(diffs)} |")
    return "\n".join(rows) + "\n"


# --- critic calibration -------------------------------------------------------------------------


def _q_and_returns(sac, episodes: list[Episode]) -> tuple[np.ndarray, np.ndarray]:
    """For every step: the critic's min-of-twin Q(s, a), and the discounted return from it to
    the horizon plus the critic's own value of the last state, discounted (what the critic's
    targets bootstrap at a time limit): calibration = Q minus that."""
    qs, targets = [], []
    for e in episodes:
        with torch.no_grad():
            obs = sac.policy.encoder.prepare(obs_to_torch({k: v[:-1] for k, v in e.obs.items()}, sac.device))
            features = sac.policy.encoder(obs, sac.language(e.language))
            q = torch.min(*sac.critic(features, torch.as_tensor(e.actions, device=sac.device))).cpu().numpy()
        qs.append(q.reshape(-1))
        targets.append(sac.discounted_returns(e).astype(np.float64))
    return np.concatenate(qs), np.concatenate(targets)


def critic_calibration(runs: list[Run], tools: dict[str, list[str]], episodes: int = 2, seed: int = 0) -> str:
    """Per run and tool group (``tools``: group name -> tools): the mean of Q - return over the
    state-actions of ``episodes`` exploration episodes per tool, with the trained critic and
    after one adaptation round (Alg. 2) on those episodes, and the mean absolute error; in the
    envs' normalised reward units (a return of 1 per step is the most one can get)."""
    rows = [
        "| run | tools | steps | Q - return, trained | after one round | abs error, trained | after one round |",
        "|---|---|---|---|---|---|---|",
    ]
    for run in runs:
        state = run.trained_sac_state()
        every = [t for group in tools.values() for t in group]
        env = run.collection_env(every[:1])
        try:
            for group, names in tools.items():
                before, after = [], []
                for tool in names:
                    learner = Learner(run.learner_spec(seed), Mode.ADAPTING, state, AdaptationOptions.alg2())
                    collector = run.collector(env, learner.sac)
                    collected = collector.collect(tool, episodes, draw_seed(np.random.default_rng(seed)))
                    q, g = _q_and_returns(learner.sac, collected)
                    before.append(q - g)
                    learner.add_and_update(collected)
                    q, g = _q_and_returns(learner.sac, collected)
                    after.append(q - g)
                b, a = np.concatenate(before), np.concatenate(after)
                rows.append(
                    f"| {run.run_dir.name} | {group} ({len(names)}) | {len(b)} | {b.mean():+.3f} | {a.mean():+.3f} "
                    f"| {np.abs(b).mean():.3f} | {np.abs(a).mean():.3f} |"
                )
        finally:
            env.close()
    return "\n".join(rows) + "\n"
