"""The rollout actor: one ManiSkill env of the task and the policy network only (encoder,
language head, actor head), serving collection requests.

A request is small: (tool, episodes, seed, weights version and reference, table reference).
The worker fetches weights only when its version is stale, and the embedding table once per
process from the reference its first request brings (not a constructor argument: a restarted
actor would need that object still alive). It answers with numpy episodes and timings.
"""

from __future__ import annotations

import os
import time

import ray
import torch

from atla_ms.language.embeddings import EmbeddingTable
from atla_ms.learners.networks import ObsSpec, Policy
from atla_ms.learners.rollout import LocalCollector, make_collection_env


def table_payload(table: EmbeddingTable) -> dict:
    """What of an embedding table goes into the object store for the workers."""
    return {
        "vectors": table.vectors,
        "ids": table.ids,
        "tools": table.tools,
        "encoder": table.encoder_key,
        "corpus": table.corpus_digest,
    }


class RolloutWorker:
    """Body of the rollout actor (``ray.remote`` is applied by the runtime, with its options)."""

    def __init__(
        self,
        task: str,
        obs_mode: str,
        tools: list[str],
        spec: ObsSpec,
        embed_dim: int | None,
        action_dim: int,
        hidden: int,
        threads: int = 1,
        sim_freq: int | None = None,
    ):
        torch.set_num_threads(threads)  # this actor's own process
        policy = Policy(spec, embed_dim, action_dim, hidden)
        env = make_collection_env(task, obs_mode, tools, sim_freq)
        self.local = LocalCollector(env, spec, policy, None, None)
        """Collects and evaluates in this process, as the in-process driver does."""
        self.version: tuple[str, int] | None = None

    def _load_table(self, ref) -> None:
        data = ray.get(ref)
        table = EmbeddingTable(data["vectors"], data["ids"], data["tools"], data["encoder"], data["corpus"])
        self.local.table, self.local.embeddings = table, torch.as_tensor(table.vectors)

    def _sync(self, request: dict) -> tuple[bool, float]:
        """The table (once) and the request's weights (when stale); whether and how long it fetched."""
        if request["table"] is not None and self.local.table is None:
            self._load_table(request["table"][0])
        if request["version"] == self.version:
            return False, 0.0
        start = time.perf_counter()
        self.local.policy.load_flat_weights(ray.get(request["weights"][0]))
        self.version = request["version"]
        return True, time.perf_counter() - start

    def _reply(self, key: str, items: list, fetched: bool, fetch_s: float, start: float) -> dict:
        timings = {"fetch_s": fetch_s, "collect_s": time.perf_counter() - start}
        return {key: items, "version": self.version, "fetched": fetched, "timings": timings, "pid": os.getpid()}

    def sample(self, request: dict) -> dict:
        """Stochastic episodes for learning (a collection request)."""
        fetched, fetch_s = self._sync(request)
        start = time.perf_counter()
        episodes = self.local.collect(request["tool"], request["episodes"], request["seed"])
        return self._reply("episodes", episodes, fetched, fetch_s, start)

    def evaluate(self, request: dict) -> dict:
        """Deterministic evaluation episodes from the request's starts (returns and successes only)."""
        fetched, fetch_s = self._sync(request)
        start = time.perf_counter()
        results = self.local.evaluate(request["tool"], request["starts"])
        return self._reply("results", results, fetched, fetch_s, start)

    def version_seen(self) -> tuple[str, int] | None:
        return self.version

    def pid(self) -> int:
        return os.getpid()
