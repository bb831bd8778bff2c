"""Training on Ray: where the actors go and how they start.

- The **learner actor** (:mod:`.learner_actor`) is the run's Learner served by Ray; after
  each change it can publish its policy as one flat float32 vector, one ``ray.put`` per version.
- **Rollout workers** (:mod:`.rollout_worker`) each own one ManiSkill env of the task and the
  policy network only. The embedding table is put into the object store once; requests carry
  its reference.
- **Collection** (:mod:`.collector`) splits requests over the workers and re-issues those
  lost to a dead worker.

:class:`RayRuntime` plugs into :func:`atla_ms.learners.trainer.start_trainer`; its pieces
(:meth:`RayRuntime.start_workers`, :meth:`RayRuntime.start_learner`) also serve adaptation.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from dataclasses import dataclass

import ray

from atla_ms.errors import ConfigError
from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.learner import LearnerSpec, Mode
from atla_ms.learners.run import Run
from atla_ms.runtime.collector import RayCollector
from atla_ms.runtime.learner_actor import LearnerActor, LearnerHandle
from atla_ms.runtime.rollout_worker import RolloutWorker, table_payload


@dataclass(frozen=True)
class RuntimeConfig:
    rollout_workers: int = 2
    """Rollout actors; each owns one env (CPU backend)."""
    address: str | None = None
    """Ray cluster address; None starts a local instance unless RAY_ADDRESS is set."""
    num_cpus: int | None = None
    """CPUs of the local instance (default: this machine's)."""
    object_store_mb: int = 512
    """Object store size of the local instance."""
    worker_cpus: float = 1.0
    """CPUs reserved per rollout actor."""
    learner_cpus: float = 0.0
    """CPUs reserved for the learner actor (it shares the machine with the workers on a laptop)."""
    worker_resources: dict[str, float] | None = None
    """Custom resources rollout actors require (e.g. {"rollout": 1} to pin them to such nodes)."""
    learner_resources: dict[str, float] | None = None
    learner_threads: int = 1
    worker_threads: int = 1

    def __post_init__(self):
        if self.rollout_workers < 0:
            raise ConfigError(f"rollout workers must be 0 (in-process) or more, not {self.rollout_workers}")
        if self.object_store_mb < 75:
            raise ConfigError(f"object_store_mb must be 75 or more (Ray's minimum), not {self.object_store_mb}")
        if min(self.learner_threads, self.worker_threads) < 1:
            raise ConfigError("learner_threads and worker_threads must be 1 or more")


def init_ray(config: RuntimeConfig) -> None:
    """Connect to a cluster (``address`` or RAY_ADDRESS, as inside ``ray job submit``) or
    start a local instance with bounded resources and no dashboard (no HTTP surface)."""
    if ray.is_initialized():
        return
    address = config.address or os.environ.get("RAY_ADDRESS")
    if address:
        ray.init(address=address, log_to_driver=False)
    else:
        ray.init(
            address="local",
            num_cpus=config.num_cpus or os.cpu_count(),
            object_store_memory=config.object_store_mb * 1024 * 1024,
            include_dashboard=False,
            log_to_driver=False,
        )


def _options(cpus: float, resources: dict | None) -> dict:
    opts = {"num_cpus": cpus}
    if resources:
        opts["resources"] = dict(resources)
    return opts


class RayRuntime:
    def __init__(self, config: RuntimeConfig = RuntimeConfig()):
        self.config = config
        self.collector: RayCollector | None = None
        self.table_ref: list | None = None

    def start(self, run: Run) -> tuple[LearnerHandle, RayCollector]:
        """The learner actor and rollout workers of ``run``'s training."""
        init_ray(self.config)
        spec = run.learner_spec()
        learner = self.start_learner(spec, spec.training_mode)
        self.collector = RayCollector(self.start_workers(run), learner, self.table_ref)
        return learner, self.collector

    def start_learner(
        self,
        spec: LearnerSpec,
        mode: Mode,
        sac_state=None,
        actor=None,
        adaptation: AdaptationOptions = AdaptationOptions(),
        prior=None,
    ) -> LearnerHandle:
        """A learner actor; given an ``actor``, a fresh Learner is built in that actor's
        process instead. ``sac_state`` and ``prior`` (ADAPTING) may be object refs."""
        cfg = self.config
        if actor is None:
            options = _options(cfg.learner_cpus, cfg.learner_resources)
            actor = (
                ray.remote(LearnerActor)
                .options(**options, max_restarts=0)
                .remote(spec, mode, sac_state, adaptation, prior, cfg.learner_threads)
            )
        else:
            ray.get(actor.rebuild.remote(spec, mode, sac_state, adaptation, prior))
        return LearnerHandle(actor)  # a new handle: a new lineage for the new learner's weights

    def start_workers(self, run: Run) -> list:
        """The rollout actors of ``run``'s task. Its embedding table is put into the object
        store once (:attr:`table_ref`); requests carry the ref and each worker fetches it once."""
        cfg = self.config
        if run.table is not None and self.table_ref is None:
            self.table_ref = [ray.put(table_payload(run.table))]  # in a list: passed on, not resolved
        options = _options(cfg.worker_cpus, cfg.worker_resources)
        worker_cls = ray.remote(RolloutWorker).options(**options, max_restarts=-1, max_task_retries=0)
        embed_dim = None if run.table is None else run.table.dim
        c = run.config
        return [
            worker_cls.remote(
                c.task,
                c.obs,
                list(run.tools),
                run.spec,
                embed_dim,
                run.action_dim,
                c.sac.hidden,
                cfg.worker_threads,
                c.sim_freq,
            )
            for _ in range(cfg.rollout_workers)
        ]


@contextmanager
def ray_session(config: RuntimeConfig):
    """Ray for one piece of work: connects (or starts a local instance) and shuts down
    afterwards only what it started, so that an instance the caller owns survives."""
    owned = not ray.is_initialized()
    init_ray(config)
    try:
        yield
    finally:
        if owned:
            ray.shutdown()
