"""Test-time adaptation jobs (one per test tool and evaluation seed), on Ray or in this
process (:func:`adapt_jobs`). On Ray they collect on rollout workers and update in learner
actors, like training.

Each job gets one rollout worker and a fresh learner built from the trained SAC
(a Learner in ADAPTING mode) in the learner actor paired with that worker (the actor
process is reused from job to job), and runs the same loop as the in-process path
(:func:`atla_ms.learners.adaptation.run_adaptation`). Jobs run concurrently, one per worker,
so that one job's updates overlap another's collection. The trained SAC state is put into the
object store once for all jobs. A job's result depends only on its tool and seed (and on the
worker's physics, which agrees with a fresh in-process env to the last bit only when that
worker served the same jobs before it, as with one worker).
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from concurrent.futures import CancelledError, ThreadPoolExecutor

import ray

from atla_ms.learners.adaptation import AdaptationResult, EvaluationPlan, round_episodes, run_adaptation
from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.buffers import ReplayBuffer
from atla_ms.learners.learner import Mode
from atla_ms.learners.local_adaptation import adapt_each
from atla_ms.learners.run import Run
from atla_ms.runtime.collector import RayCollector
from atla_ms.runtime.ray_runtime import RayRuntime, RuntimeConfig, init_ray, ray_session


def adapt_jobs(
    run: Run,
    sac_state: dict,
    jobs: list[tuple[str, int]],
    *,
    iterations: int,
    episodes: int | None,
    plan: EvaluationPlan | None,
    options: AdaptationOptions,
    prior: ReplayBuffer | None = None,
    workers: int = 0,
    on_done: Callable[[AdaptationResult], None] | None = None,
) -> list[AdaptationResult]:
    """Each (tool, seed) job adapted from ``sac_state``: on Ray with ``workers`` rollout
    workers (one job per worker at a time), or with 0 one after another in this process, on
    one collection env. Results in the order of ``jobs``."""
    if workers > 0:
        config = RuntimeConfig(rollout_workers=min(workers, len(jobs)))
        with ray_session(config):
            adaptation = RayAdaptation(run, config)
            try:
                return adaptation.run(
                    sac_state, jobs, iterations=iterations, episodes=episodes, on_done=on_done, plan=plan,
                    options=options, prior=prior,
                )  # fmt: skip
            finally:
                adaptation.close()
    env = run.collection_env([jobs[0][0]])
    try:
        return adapt_each(
            run, sac_state, env, jobs, iterations=iterations, episodes=episodes, plan=plan, options=options,
            prior=prior, on_done=on_done,
        )  # fmt: skip
    finally:
        env.close()


class RayAdaptation:
    """Rollout workers of one trained run, serving any number of adaptation jobs."""

    def __init__(self, run: Run, config: RuntimeConfig = RuntimeConfig()):
        init_ray(config)
        self.trained_run = run
        self.runtime = RayRuntime(config)
        self.workers = self.runtime.start_workers(run)
        self.actors: list = [None] * len(self.workers)
        """The learner actor each worker's jobs reuse (started with its first job)."""
        self.reissued = 0

    def run(
        self,
        sac_state: dict,
        jobs: list[tuple[str, int]],
        *,
        iterations: int,
        episodes: int | None = None,
        keep_state: bool = False,
        on_done: Callable[[AdaptationResult], None] | None = None,
        plan: EvaluationPlan | None = None,
        options: AdaptationOptions = AdaptationOptions(),
        prior: ReplayBuffer | None = None,
    ) -> list[AdaptationResult]:
        """Adapt ``sac_state`` to each (tool, seed) in ``jobs``; results in the order of ``jobs``.
        ``prior``: the run's training replay, for the options that read it (put once, like the state).
        A failed job's error is raised once the jobs in flight beside it have ended; the jobs
        still queued do not start. Ctrl-C waits for none and ends the workers and actors."""
        episodes = round_episodes(episodes, self.trained_run.config.episodes_per_collect)
        state_ref = ray.put(sac_state)
        prior_ref = None if prior is None else ray.put(prior)
        free: queue.Queue = queue.Queue()  # indices of the workers without a job
        for i in range(len(self.workers)):
            free.put(i)
        lock = threading.Lock()
        stopped = threading.Event()  # set by a failed job or Ctrl-C: the queued jobs do not start

        def one(job: tuple[str, int]) -> AdaptationResult:
            if stopped.is_set():
                raise CancelledError
            tool, seed = job
            i = free.get()  # one thread at a time holds worker i and its actor
            try:
                learner = self.runtime.start_learner(
                    self.trained_run.learner_spec(seed), Mode.ADAPTING, state_ref, self.actors[i], options, prior_ref
                )
                self.actors[i] = learner.actor
                collector = RayCollector([self.workers[i]], learner, self.runtime.table_ref)
                result = run_adaptation(
                    learner, collector, tool, iterations=iterations, episodes=episodes, seed=seed,
                    keep_state=keep_state, plan=plan,
                )  # fmt: skip
                with lock:
                    self.reissued += collector.reissued
                    if on_done is not None:
                        on_done(result)
                return result
            except BaseException:
                stopped.set()
                raise
            finally:
                free.put(i)

        pool = ThreadPoolExecutor(max_workers=len(self.workers), thread_name_prefix="adapt")
        interrupted = False
        try:
            futures = [pool.submit(one, job) for job in jobs]
            return [f.result() for f in futures]
        except KeyboardInterrupt:
            # Ctrl-C: the jobs in flight would run to their end (a tool's whole adaptation)
            # before their threads could be joined. They are not waited for; the workers and
            # actors go, so that they fail soon even where the Ray session outlives this driver.
            interrupted = True
            stopped.set()
            self.close()
            raise
        finally:
            pool.shutdown(wait=not interrupted, cancel_futures=True)

    def close(self) -> None:
        for handle in self.workers + [a for a in self.actors if a is not None]:
            ray.kill(handle, no_restart=True)
