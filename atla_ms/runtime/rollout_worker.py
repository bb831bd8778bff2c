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
from atla_ms.learners.rollout import collect, make_collection_env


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
    ):
        torch.set_num_threads(threads)  # this actor's own process
        self.env = make_collection_env(task, obs_mode, tools)
        self.spec = spec
        self.policy = Policy(spec, embed_dim, action_dim, hidden)
        self.table: EmbeddingTable | None = None
        self.embeddings: torch.Tensor | None = None
        self.version: tuple[str, int] | None = None

    def _load_table(self, ref) -> None:
        data = ray.get(ref)
        self.table = EmbeddingTable(data["vectors"], data["ids"], data["tools"], data["encoder"], data["corpus"])
        self.embeddings = torch.as_tensor(self.table.vectors)

    def sample(self, request: dict) -> dict:
        if request["table"] is not None and self.table is None:
            self._load_table(request["table"][0])
        fetched, fetch_s = False, 0.0
        if request["version"] != self.version:
            start = time.perf_counter()
            self.policy.load_flat_weights(ray.get(request["weights"][0]))
            self.version, fetched = request["version"], True
            fetch_s = time.perf_counter() - start
        start = time.perf_counter()
        tool = request["tool"]
        rows = None if self.table is None else self.table.rows(tool)
        episodes = collect(
            self.env, self.spec, self.policy, self.embeddings, rows, tool, request["episodes"], request["seed"]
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
