"""Test-time adaptation in this process: Alg. 2's loop (:func:`~atla_ms.learners.adaptation.run_adaptation`)
over an in-process :class:`~atla_ms.learners.learner.Learner` and a collector on one env, for
one tool (:func:`adapt`) or a list of (tool, seed) jobs (:func:`adapt_each`)."""

from __future__ import annotations

from contextlib import contextmanager

import torch

from atla_ms.learners.adaptation import PAPER_ROUNDS, AdaptationResult, EvaluationPlan, round_episodes, run_adaptation
from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.buffers import ReplayBuffer
from atla_ms.learners.learner import Learner, Mode
from atla_ms.learners.run import Run
from atla_ms.learners.sac import SAC, SACConfig


@contextmanager
def torch_threads(n: int):
    """torch's intra-op threads set to ``n`` for a piece of work, and restored afterwards
    (in-process adaptation computes as the run's learner did, without changing its caller)."""
    previous = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(previous)


def sac_from_state(run: Run, sac_state: dict) -> SAC:
    """A SAC of ``run``'s shapes holding ``sac_state`` (to act, record or save)."""
    sac = SAC(run.spec, run.action_dim, run.embeddings, SACConfig(**sac_state["config"]))
    sac.load_state_dict(sac_state)
    return sac


def adapt(
    run: Run,
    sac_state: dict,
    tool: str,
    env,
    *,
    iterations: int = PAPER_ROUNDS,
    episodes: int | None = None,
    seed: int = 0,
    keep_state: bool = False,
    plan: EvaluationPlan | None = None,
    options: AdaptationOptions = AdaptationOptions(),
    prior: ReplayBuffer | None = None,
    on_round=None,
) -> AdaptationResult:
    """Alg. 2 in this process on ``env`` (a collection env of the run's task): a fresh
    adapting learner from ``sac_state``, which stays untouched; ``prior``: the run's training
    replay, for the options that read it; ``on_round``: as :func:`run_adaptation`'s."""
    with torch_threads(run.config.torch_threads):
        learner = Learner(run.learner_spec(seed), Mode.ADAPTING, sac_state, options, prior)
        collector = run.collector(env, learner.sac)
        episodes = round_episodes(episodes, run.config.episodes_per_collect)
        return run_adaptation(
            learner, collector, tool, iterations=iterations, episodes=episodes, seed=seed, keep_state=keep_state,
            plan=plan, on_round=on_round,
        )  # fmt: skip


def adapt_each(
    run: Run,
    sac_state: dict,
    env,
    jobs: list[tuple[str, int]],
    *,
    iterations: int,
    episodes: int | None,
    plan: EvaluationPlan | None,
    options: AdaptationOptions,
    prior: ReplayBuffer | None = None,
    on_done=None,
) -> list[AdaptationResult]:
    """Alg. 2 for each (tool, seed) job, one after another in this process, on ``env``."""
    results = []
    for tool, seed in jobs:
        results.append(
            adapt(
                run, sac_state, tool, env, iterations=iterations, episodes=episodes, seed=seed, plan=plan,
                options=options, prior=prior,
            )
        )  # fmt: skip
        if on_done is not None:
            on_done(results[-1])
    return results
