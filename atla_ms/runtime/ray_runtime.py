"""Training on Ray: rollout worker actors, a central learner actor, versioned weight broadcast
and fault-tolerant collection.

- The **learner actor** wraps :class:`atla_ms.learners.learner.Learner` (SAC + Reptile or the
  multi-task buffer). After each change it can publish its policy as one flat float32 vector
  with a single ``ray.put`` per version.
- **Rollout workers** each own one ManiSkill env of the task and the policy network only
  (encoder, language head, actor head). The embedding table is put into the object store
  once; requests carry its reference and each worker fetches it once. A request is small
  (tool, number of episodes, seed, weights version and reference, table reference); a worker
  fetches weights only when its version is stale, and answers with numpy episodes,
  statistics and timings.
- **Fault tolerance**: workers restart on death (``max_restarts=-1``). The collector notices
  a lost request (``RayActorError``), waits for the restart and re-issues the same request
  (same seed: the same starts and descriptions; a fresh PhysX scene may differ from a
  long-lived one in the last bits): transitions are neither lost nor counted twice, because
  only delivered results are counted.
- A collection is **submitted** (:class:`PendingCollection`) and waited for separately, so
  the driver can let the learner update while the next round is collected (the multi-task
  baselines' ``overlap_collection``).
"""

from __future__ import annotations

import os
import time
import uuid
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from atla_ms.learners.networks import ObsSpec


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


def init_ray(config: RuntimeConfig) -> None:
    """Connect to a cluster (``address`` or RAY_ADDRESS, as inside ``ray job submit``) or
    start a local instance with bounded resources and no dashboard (no HTTP surface)."""
    import ray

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


class RolloutWorker:
    """Body of the rollout actor (decorated with ``ray.remote`` in :meth:`RayRuntime.start`)."""

    def __init__(
        self,
        task: str,
        obs_mode: str,
        tools: list[str],
        spec: dict,
        embed_dim: int | None,
        action_dim: int,
        hidden: int,
        threads: int = 1,
    ):
        import torch

        from atla_ms.learners.networks import Policy
        from atla_ms.learners.rollout import make_collection_env

        torch.set_num_threads(threads)
        self.env = make_collection_env(task, obs_mode, tools)
        self.spec = ObsSpec.from_dict(spec)
        self.policy = Policy(self.spec, embed_dim, action_dim, hidden)
        self.table = None
        self.embeddings = None
        self.version: tuple[str, int] | None = None
        self.fetches = 0

    def _load_table(self, ref) -> None:
        """The embedding table, fetched once per process from the ref its first request brings
        (not a constructor argument: a restarted actor would need that object still alive)."""
        import ray
        import torch

        from atla_ms.language.embeddings import EmbeddingTable

        data = ray.get(ref)
        self.table = EmbeddingTable(data["vectors"], data["ids"], data["tools"], data["encoder"], data["corpus"])
        self.embeddings = torch.as_tensor(self.table.vectors)

    def sample(self, request: dict) -> dict:
        import ray

        from atla_ms.learners.trainer import collect_with

        if request["table"] is not None and self.table is None:
            self._load_table(request["table"][0])
        fetched = False
        if request["version"] != self.version:
            start = time.perf_counter()
            self.policy.load_flat_weights(ray.get(request["weights"][0]))
            self.version, fetched = request["version"], True
            self.fetches += 1
            fetch_s = time.perf_counter() - start
        else:
            fetch_s = 0.0
        start = time.perf_counter()
        episodes = collect_with(
            self.env,
            self.spec,
            self.policy,
            self.embeddings,
            self.table,
            request["tool"],
            request["episodes"],
            request["seed"],
        )
        return {
            "episodes": episodes,
            "version": self.version,
            "fetched": fetched,
            "timings": {"fetch_s": fetch_s, "collect_s": time.perf_counter() - start},
            "pid": os.getpid(),
        }

    def version_seen(self) -> tuple[str, int] | None:
        return self.version

    def pid(self) -> int:
        return os.getpid()


class LearnerHandle:
    """The learner actor behind the local :class:`Learner`'s interface (blocking calls)."""

    def __init__(self, actor):
        self.actor = actor
        self.lineage = uuid.uuid4().hex[:12]
        """Tags this learner's weight versions: workers serve many learners (one per
        adaptation), and version 3 of one is not version 3 of another."""
        self._published: tuple[tuple[str, int], object] | None = None

    def __getattr__(self, name):
        import ray

        method = getattr(self.actor, name)
        return lambda *args, **kwargs: ray.get(method.remote(*args, **kwargs))

    @property
    def updates(self) -> int:
        import ray

        return ray.get(self.actor.get_updates.remote())

    def published(self) -> tuple[tuple[str, int], object]:
        """The current weights' (lineage, version) and object ref, published at most once per version."""
        import ray

        version = (self.lineage, ray.get(self.actor.get_version.remote()))
        if self._published is None or self._published[0] != version:
            number, ref = ray.get(self.actor.publish.remote())
            self._published = ((self.lineage, number), ref)
        return self._published


class RemoteLearner:
    """Body of the learner actor: the local Learner plus publishing."""

    def __init__(self, *args, **kwargs):
        self._ref = None
        self.rebuild(*args, **kwargs)

    def rebuild(self, *args, **kwargs) -> None:
        """A fresh Learner in this same process (adaptation jobs reuse their actor: a new
        process per job would cost its start-up, about as long as a short job)."""
        from atla_ms.learners.learner import Learner

        self.learner = Learner(*args, **kwargs)

    def get_updates(self):
        return self.learner.updates

    def get_version(self):
        return self.learner.version

    def publish(self):
        """One ray.put per version; the ref travels inside a list so that it is not resolved."""
        import ray

        version, flat = self.learner.weights()
        self._ref = ray.put(flat)
        return version, [self._ref]


#: Learner methods the driver calls on the actor. Ray serves only methods defined on the actor
#: class, so each is added to RemoteLearner as a forwarding method.
FORWARDED = (
    "begin_tool",
    "begin_adaptation",
    "add_episodes",
    "base_update",
    "meta_update",
    "end_tool",
    "add_and_update",
    "state",
    "load_state",
    "save_buffer",
    "load_buffer",
    "buffer_sizes",
    "parameter_counts",
)


def _forward(name: str):
    def method(self, *args, **kwargs):
        return getattr(self.learner, name)(*args, **kwargs)

    method.__name__ = method.__qualname__ = name
    return method


for _name in FORWARDED:
    setattr(RemoteLearner, _name, _forward(_name))


class RayCollector:
    """Splits each collection over the rollout workers; re-issues requests lost to a dead worker."""

    def __init__(
        self,
        workers: list,
        learner: LearnerHandle,
        table: list | None = None,
        retry_wait_s: float = 0.5,
        max_retries: int = 20,
    ):
        self.workers, self.learner, self.table = workers, learner, table
        self.retry_wait_s, self.max_retries = retry_wait_s, max_retries
        self.reissued = 0
        self.weight_fetches = 0

    def collect(self, tool: str, episodes: int, seed: int) -> list:
        return self.submit(tool, episodes, seed).result()

    def submit(self, tool: str, episodes: int, seed: int) -> PendingCollection:
        """Send a collection to the workers with the weights published now; returns at once."""
        version, weights = self.learner.published()
        chunks = [n for n in np.array_split(np.arange(episodes), min(len(self.workers), episodes)) if len(n)]
        requests = [
            {
                "tool": tool,
                "episodes": len(chunk),
                "seed": seed + 1_000_003 * i,
                "version": version,
                "weights": weights,
                "table": self.table,
            }
            for i, chunk in enumerate(chunks)
        ]
        return PendingCollection(self, requests)

    def close(self) -> None:
        import ray

        for w in self.workers:
            ray.kill(w, no_restart=True)
        ray.kill(self.learner.actor, no_restart=True)


class PendingCollection:
    """A collection in flight on the rollout workers. :meth:`result` waits for it, re-issuing
    any request whose worker died (the same request: same seed, same weights version)."""

    def __init__(self, collector: RayCollector, requests: list[dict]):
        self.collector, self.requests = collector, requests
        self.pending = {collector.workers[i].sample.remote(r): i for i, r in enumerate(requests)}

    def result(self) -> list:
        import ray
        from ray.exceptions import RayActorError

        c = self.collector
        results: dict[int, dict] = {}
        attempts = dict.fromkeys(self.pending.values(), 0)
        while self.pending:
            done, _ = ray.wait(list(self.pending), num_returns=1)
            ref = done[0]
            i = self.pending.pop(ref)
            try:
                results[i] = ray.get(ref)
            except RayActorError as error:
                attempts[i] += 1
                if attempts[i] > c.max_retries:
                    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
                    reason = lines[-1] if lines else type(error).__name__
                    raise RuntimeError(
                        f"rollout worker {i} kept dying ({attempts[i]} attempts at one request); Ray's last word: {reason}"
                    ) from error
                c.reissued += 1
                time.sleep(c.retry_wait_s)  # let Ray restart the actor
                self.pending[c.workers[i].sample.remote(self.requests[i])] = i
        c.weight_fetches += sum(r["fetched"] for r in results.values())
        return [e for i in sorted(results) for e in results[i]["episodes"]]


class RayRuntime:
    """Plugged into :class:`atla_ms.learners.trainer.Trainer` to run it on Ray. Its pieces
    (:meth:`start_workers`, :meth:`start_learner`) also serve adaptation on Ray."""

    def __init__(self, config: RuntimeConfig = RuntimeConfig()):
        self.config = config
        self.collector: RayCollector | None = None
        self.table_ref: list | None = None

    def start(self, trainer, learner_args: tuple):
        init_ray(self.config)
        learner = self.start_learner(learner_args)
        workers = self.start_workers(trainer)
        self.collector = RayCollector(workers, learner, self.table_ref)
        return learner, self.collector

    def start_learner(self, learner_args: tuple, actor=None, **kwargs) -> LearnerHandle:
        """A learner actor; ``learner_args`` as for :class:`Learner`, with the runtime's torch
        threads. Given an ``actor``, a fresh Learner is built in that actor's process instead."""
        import ray

        cfg = self.config
        args = (*learner_args[:-1], cfg.learner_threads)
        if actor is None:
            actor = (
                ray.remote(RemoteLearner)
                .options(**_options(cfg.learner_cpus, cfg.learner_resources), max_restarts=0)
                .remote(*args, **kwargs)
            )
        else:
            ray.get(actor.rebuild.remote(*args, **kwargs))
        return LearnerHandle(actor)  # a new handle: a new lineage for the new learner's weights

    def start_workers(self, trainer) -> list:
        """The rollout actors of ``trainer``'s task. Its embedding table is put into the object
        store once (:attr:`table_ref`); requests carry the ref and each worker fetches it once."""
        import ray

        cfg = self.config
        if trainer.table is not None and self.table_ref is None:
            t = trainer.table
            # In a list, so that Ray passes the ref on instead of resolving it.
            self.table_ref = [
                ray.put(
                    {
                        "vectors": t.vectors,
                        "ids": t.ids,
                        "tools": t.tools,
                        "encoder": t.encoder_key,
                        "corpus": t.corpus_digest,
                    }
                )
            ]
        worker_cls = ray.remote(RolloutWorker).options(
            **_options(cfg.worker_cpus, cfg.worker_resources), max_restarts=-1, max_task_retries=0
        )
        embed_dim = None if trainer.table is None else trainer.table.dim
        return [
            worker_cls.remote(
                trainer.config.task,
                trainer.config.obs,
                trainer.tools,
                trainer.spec.to_dict(),
                embed_dim,
                trainer.action_dim,
                trainer.method.hidden,
                cfg.worker_threads,
            )
            for _ in range(cfg.rollout_workers)
        ]


@contextmanager
def ray_session(config: RuntimeConfig):
    """Ray for one piece of work: connects (or starts a local instance) and shuts down
    afterwards only what it started, so that an instance the caller owns survives."""
    import ray

    owned = not ray.is_initialized()
    init_ray(config)
    try:
        yield
    finally:
        if owned:
            ray.shutdown()
