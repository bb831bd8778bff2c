"""Replay buffers that store whole episodes.

An episode of ``T`` transitions keeps its ``T + 1`` observation frames once: the next
observation of step ``t`` is frame ``t + 1``, so images are never stored twice (memory per
transition is ``(T + 1) / T`` of the raw frame bytes). Each transition carries the row of its
language description in the embedding table (an int, never the vector), and ``terminated``
and ``truncated`` are kept apart: only termination stops bootstrapping.

Capacity is in transitions; the oldest whole episodes are evicted first.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from atla_ms.errors import NonFiniteError


@dataclass
class Episode:
    obs: dict[str, np.ndarray]
    """Frames, ``T + 1`` rows per key: float32 state vectors or uint8 images."""
    actions: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    language: np.ndarray
    """Embedding-table row of the description each step was conditioned on (int64, -1: none)."""
    tool: str = ""
    info: dict = field(default_factory=dict)
    values: np.ndarray | None = None
    """Per step, a reference value of the state (float32; adapting with a calibrated critic
    sets it, :meth:`~atla_ms.learners.sac.SAC.discounted_returns`); None elsewhere."""

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def episode_return(self) -> float:
        return float(self.rewards.sum())

    def check_finite(self) -> None:
        where = f" (tool {self.tool})"
        for name, array in [
            *(("obs/" + k, v) for k, v in self.obs.items()),
            ("actions", self.actions),
            ("rewards", self.rewards),
        ]:
            if array.dtype.kind == "f" and not np.isfinite(array).all():
                step = int(np.argwhere(~np.isfinite(array.reshape(len(array), -1)))[0][0])
                raise NonFiniteError(
                    f"non-finite value in {name} at step {step}{where}: the environment or the policy produced NaN/inf"
                )

    def nbytes(self) -> int:
        return (
            sum(v.nbytes for v in self.obs.values())
            + self.actions.nbytes
            + self.rewards.nbytes
            + self.terminated.nbytes
            + self.truncated.nbytes
            + self.language.nbytes
        )


@dataclass
class Batch:
    obs: dict[str, np.ndarray]
    actions: np.ndarray
    rewards: np.ndarray
    next_obs: dict[str, np.ndarray]
    terminated: np.ndarray
    language: np.ndarray
    from_meta: np.ndarray
    """True for samples drawn from the meta buffer (for the mixing test and logs)."""
    values: np.ndarray | None = None
    """Each sample's reference value (:attr:`Episode.values`; NaN for a sample whose episode
    has none), where any episode in the buffers sampled has them; None otherwise."""


_STEP_DTYPES = {"actions": np.float32, "rewards": np.float32, "terminated": np.float32, "language": np.int64}
"""The per-step arrays of a batch, in the dtypes the learner takes."""


def _is_image(frames: np.ndarray) -> bool:
    return frames.dtype == np.uint8


class ReplayBuffer:
    def __init__(self, capacity: int | None = None):
        self.capacity = capacity
        """Transitions kept at most (``None``: unbounded)."""
        self.episodes: deque[Episode] = deque()
        self.added = 0
        """Episodes ever added, evicted and cleared ones included: their numbers on disk
        (:mod:`atla_ms.learners.buffer_store`)."""
        self._size = 0
        self._cumulative: np.ndarray | None = None
        self._columns: dict | None = None

    def __len__(self) -> int:
        return self._size

    def add(self, episode: Episode) -> None:
        episode.check_finite()
        if len(episode) == 0:
            return
        self.episodes.append(episode)
        self.added += 1
        self._size += len(episode)
        while self.capacity is not None and self._size > self.capacity and len(self.episodes) > 1:
            self._size -= len(self.episodes.popleft())
        self._cumulative = self._columns = None

    def clear(self) -> None:
        self.episodes.clear()
        self._size = 0
        self._cumulative = self._columns = None

    def nbytes(self) -> int:
        return sum(e.nbytes() for e in self.episodes)

    def _locate(self, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The live episode of each flat transition index, and the step within it."""
        if self._cumulative is None:
            self._cumulative = np.cumsum([len(e) for e in self.episodes])
        episode = np.searchsorted(self._cumulative, flat, side="right")
        start = np.where(episode > 0, self._cumulative[np.maximum(episode - 1, 0)], 0)
        return episode, flat - start

    def _packed(self) -> dict:
        """The live episodes' per-step arrays and state frames, each concatenated once after
        the buffer changed: a batch is then one indexing per array, not a loop over the
        episodes it touches. Image frames are not copied (they are the bulk of the memory):
        only their keys are listed."""
        if self._columns is None:
            episodes = self.episodes
            self._columns = {
                key: np.concatenate([getattr(e, key) for e in episodes]).astype(dtype, copy=False)
                for key, dtype in _STEP_DTYPES.items()
            }
            self._columns["frames"] = {  # in the first episode's dtype, as a batch copy cast them
                k: np.concatenate([e.obs[k] for e in episodes]).astype(v.dtype, copy=False)
                for k, v in episodes[0].obs.items()
                if not _is_image(v)
            }
            self._columns["images"] = [k for k, v in episodes[0].obs.items() if _is_image(v)]
            if any(e.values is not None for e in episodes):
                self._columns["values"] = np.concatenate(
                    [np.full(len(e), np.nan, np.float32) if e.values is None else e.values for e in episodes]
                ).astype(np.float32, copy=False)
        return self._columns

    def sample_indices(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` flat transition indices, uniform over the live transitions."""
        if self._size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return rng.integers(0, self._size, size=n)

    def gather(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        """Arrays of the transitions at the flat indices ``flat`` (see :meth:`sample_indices`)."""
        flat = np.asarray(flat, np.int64)
        if flat.ndim != 1:
            raise TypeError(f"gather takes a 1-d array of flat transition indices, not one of shape {flat.shape}")
        columns, (episode, step) = self._packed(), self._locate(flat)
        frame = flat + episode  # each earlier episode holds one frame more than its transitions
        out = {key: columns[key][flat] for key in _STEP_DTYPES}
        if "values" in columns:
            out["values"] = columns["values"][flat]
        out["obs"] = {k: v[frame] for k, v in columns["frames"].items()}
        out["next_obs"] = {k: v[frame + 1] for k, v in columns["frames"].items()}
        if columns["images"]:
            self._gather_images(columns["images"], episode, step, out)
            keys = list(self.episodes[0].obs)  # the episodes' own key order
            out["obs"], out["next_obs"] = ({k: out[side][k] for k in keys} for side in ("obs", "next_obs"))
        return out

    def _gather_images(self, keys: list[str], episode: np.ndarray, step: np.ndarray, out: dict) -> None:
        """Image frames, copied from each touched episode (a batch's copy dwarfs the loop)."""
        first = self.episodes[0].obs
        for k in keys:
            out["obs"][k] = np.empty((len(step), *first[k].shape[1:]), first[k].dtype)
            out["next_obs"][k] = np.empty_like(out["obs"][k])
        for index in np.unique(episode):
            where = np.flatnonzero(episode == index)
            e, t = self.episodes[int(index)], step[where]
            for k in keys:
                out["obs"][k][where] = e.obs[k][t]
                out["next_obs"][k][where] = e.obs[k][t + 1]

    def sample_episodes(self, n_transitions: int, rng: np.random.Generator) -> list[Episode]:
        """Whole episodes drawn at random until about ``n_transitions`` are covered."""
        chosen, covered = [], 0
        order = rng.permutation(len(self.episodes))
        for i in order:
            if covered >= n_transitions:
                break
            chosen.append(self.episodes[int(i)])
            covered += len(self.episodes[int(i)])
        return chosen


def sample_mixed(
    base: ReplayBuffer, meta: ReplayBuffer | None, batch_size: int, meta_fraction: float, rng: np.random.Generator
) -> Batch:
    """A batch with ``meta_fraction`` of it from the meta buffer (0 at test time)."""
    n_meta = int(round(batch_size * meta_fraction)) if meta is not None and len(meta) > 0 else 0
    parts, flags = [], []
    if batch_size - n_meta > 0:
        parts.append(base.gather(base.sample_indices(batch_size - n_meta, rng)))
        flags.append(np.zeros(batch_size - n_meta, bool))
    if n_meta:
        parts.append(meta.gather(meta.sample_indices(n_meta, rng)))
        flags.append(np.ones(n_meta, bool))

    def cat(key):
        if len(parts) == 1:
            return parts[0][key]
        if isinstance(parts[0][key], dict):
            return {k: np.concatenate([p[key][k] for p in parts]) for k in parts[0][key]}
        return np.concatenate([p[key] for p in parts])

    values = None
    if any("values" in p for p in parts):
        values = np.concatenate(
            [p["values"] if "values" in p else np.full(len(p["actions"]), np.nan, np.float32) for p in parts]
        )

    return Batch(
        cat("obs"),
        cat("actions"),
        cat("rewards"),
        cat("next_obs"),
        cat("terminated"),
        cat("language"),
        np.concatenate(flags),
        values,
    )
