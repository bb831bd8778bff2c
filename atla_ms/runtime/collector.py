"""Collection on the rollout workers: each request split over the workers, submitted at
once and waited for separately (so the driver can let the learner update while the next
round is collected), and re-issued when its worker dies.

Fault tolerance: workers restart on death (``max_restarts=-1``). A lost request
(``RayActorError``) is re-issued to the restarted worker unchanged (same seed: the same
starts and descriptions; a fresh PhysX scene may differ from a long-lived one in the last
bits), so transitions are neither lost nor counted twice: only delivered results count.
"""

from __future__ import annotations

import time

import numpy as np
import ray
from ray.exceptions import RayActorError

#: Seeds of one request's chunks: far apart, so that no two chunks share a stream.
CHUNK_SEED_STRIDE = 1_000_003


class RayCollector:
    def __init__(
        self, workers: list, learner, table: list | None = None, retry_wait_s: float = 0.5, max_retries: int = 20
    ):
        """``learner``: a :class:`~atla_ms.runtime.learner_actor.LearnerHandle` whose published
        weights the requests carry; ``table``: the embedding table's ref, in a list."""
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
                "seed": seed + CHUNK_SEED_STRIDE * i,
                "version": version,
                "weights": weights,
                "table": self.table,
            }
            for i, chunk in enumerate(chunks)
        ]
        return PendingCollection(self, requests)

    def evaluate(self, tool: str, starts: list[tuple[int, int]]) -> list[tuple[float, bool]]:
        """Deterministic episodes from ``starts`` with the weights published now, split over
        the workers; (return, success) per start, in the order of ``starts``."""
        version, weights = self.learner.published()
        chunks = [c for c in np.array_split(np.arange(len(starts)), min(len(self.workers), len(starts))) if len(c)]
        requests = [
            {
                "tool": tool,
                "starts": [starts[i] for i in chunk],
                "version": version,
                "weights": weights,
                "table": self.table,
            }
            for chunk in chunks
        ]
        return PendingCollection(self, requests, method="evaluate", key="results").result()

    def close(self) -> None:
        for w in self.workers:
            ray.kill(w, no_restart=True)
        ray.kill(self.learner.actor, no_restart=True)


class PendingCollection:
    """Requests in flight on the rollout workers (``method``: ``sample`` for a collection,
    ``evaluate`` for evaluation episodes). :meth:`result` waits for them, re-issuing any
    request whose worker died (the same request: same seed or starts, same weights version)."""

    def __init__(self, collector: RayCollector, requests: list[dict], method: str = "sample", key: str = "episodes"):
        self.collector, self.requests, self.method, self.key = collector, requests, method, key
        self.pending = {self._send(i): i for i in range(len(requests))}

    def _send(self, i: int):
        return getattr(self.collector.workers[i], self.method).remote(self.requests[i])

    def result(self) -> list:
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
                        f"rollout worker {i} kept dying ({attempts[i]} attempts at one request); "
                        f"Ray's last word: {reason}"
                    ) from error
                c.reissued += 1
                time.sleep(c.retry_wait_s)  # let Ray restart the actor
                self.pending[self._send(i)] = i
        c.weight_fetches += sum(r["fetched"] for r in results.values())
        return [item for i in sorted(results) for item in results[i][self.key]]
