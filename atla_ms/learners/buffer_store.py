"""A replay buffer on disk that a checkpoint extends instead of rewriting.

Rewriting the whole buffer at every checkpoint costs time in proportion to how full it is
(a meta buffer of 30,000 128x128 rgb transitions is about 1.5 GB per view). Here a checkpoint
writes only the episodes added since the previous one, as one segment file, and drops the
segments whose episodes the buffer has since evicted, so its cost stays flat as the buffer
fills.

Episodes are numbered in the order they were added (``ReplayBuffer.added`` counts them,
evicted ones included); a buffer evicts oldest first, so the live ones are the last
``len(buffer.episodes)`` numbers. The folder holds::

    manifest.json                 {"added": N, "live": L, "segments": [{"file", "start", "end"}]}
    episodes-<start>-<end>.npz    episodes start .. end - 1

The manifest is the commit point: a segment is written first, the manifest then names it
(each atomically), and only then are unnamed segments removed, so an interrupted checkpoint
leaves the previous one readable. Loading restores the live episodes in order, so a resumed
buffer samples exactly as the saved one would have.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from atla_ms.atomic import atomic_file, write_text_atomic
from atla_ms.errors import CheckpointError
from atla_ms.learners.buffers import Episode, ReplayBuffer

MANIFEST = "manifest.json"
FIELDS = ("actions", "rewards", "terminated", "truncated", "language")


def write_episodes(path: Path, episodes: list[Episode]) -> Path:
    """Episodes as one ``.npz`` (``<i>/obs/<key>``, ``<i>/<field>``, ``tools``), atomically."""
    arrays: dict[str, np.ndarray] = {"count": np.array(len(episodes))}
    for i, e in enumerate(episodes):
        for k, v in e.obs.items():
            arrays[f"{i}/obs/{k}"] = v
        for name in FIELDS:
            arrays[f"{i}/{name}"] = getattr(e, name)
    arrays["tools"] = np.array([e.tool for e in episodes], dtype=str)
    with atomic_file(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays)  # a file object: np.savez would append .npz to a path
    return Path(path)


def read_episodes(path: Path) -> list[Episode]:
    """The episodes of :func:`write_episodes`' file, in order (keys grouped in one pass)."""
    with np.load(path) as data:
        keys: dict[int, list[str]] = {}
        for key in data.files:
            head, _, rest = key.partition("/")
            if rest:
                keys.setdefault(int(head), []).append(rest)
        tools = data["tools"].tolist()
        episodes = []
        for i in range(int(data["count"])):
            obs = {rest[len("obs/") :]: data[f"{i}/{rest}"] for rest in keys[i] if rest.startswith("obs/")}
            fields = [data[f"{i}/{name}"] for name in FIELDS]
            episodes.append(Episode(obs, *fields, tool=tools[i]))
    return episodes


class BufferStore:
    """One buffer's folder (``checkpoints/buffer`` of a run)."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)

    def exists(self) -> bool:
        return (self.folder / MANIFEST).is_file()

    def _manifest(self) -> dict | None:
        if not self.exists():
            return None
        try:
            manifest = json.loads((self.folder / MANIFEST).read_text())
            int(manifest["added"]), int(manifest["live"]), list(manifest["segments"])
        except (ValueError, KeyError, TypeError) as exc:
            raise CheckpointError(
                f"{self.folder / MANIFEST} is damaged ({exc}); delete {self.folder} to resume without the replay buffer"
            ) from exc
        return manifest

    def save(self, buffer: ReplayBuffer) -> int:
        """Write the episodes added since the last save; returns how many were written."""
        live = len(buffer.episodes)
        live_start = buffer.added - live
        manifest = self._manifest()
        if manifest is None or manifest["added"] > buffer.added:  # nothing saved, or another buffer's
            manifest = {"added": live_start, "segments": []}
        start = max(manifest["added"], live_start)
        segments = [s for s in manifest["segments"] if s["end"] > live_start]
        if start < buffer.added:
            name = f"episodes-{start:09d}-{buffer.added:09d}.npz"
            write_episodes(self.folder / name, list(buffer.episodes)[start - live_start :])
            segments.append({"file": name, "start": start, "end": buffer.added})
        self.folder.mkdir(parents=True, exist_ok=True)
        write_text_atomic(
            self.folder / MANIFEST, json.dumps({"added": buffer.added, "live": live, "segments": segments}, indent=1)
        )
        named = {s["file"] for s in segments}
        for stale in self.folder.glob("episodes-*.npz"):
            if stale.name not in named:
                stale.unlink(missing_ok=True)
        return buffer.added - start

    def load(self, buffer: ReplayBuffer) -> ReplayBuffer:
        """Replace ``buffer``'s episodes with the saved live ones."""
        manifest = self._manifest()
        if manifest is None:
            raise CheckpointError(f"no replay buffer saved in {self.folder}")
        live_start = manifest["added"] - manifest["live"]
        buffer.clear()
        for segment in manifest["segments"]:
            path = self.folder / segment["file"]
            if not path.is_file():
                raise CheckpointError(f"{path} is missing; delete {self.folder} to resume without the replay buffer")
            for number, episode in enumerate(read_episodes(path), start=segment["start"]):
                if number >= live_start:
                    buffer.add(episode)
        if len(buffer.episodes) != manifest["live"]:
            raise CheckpointError(
                f"{self.folder} holds {len(buffer.episodes)} live episodes, its manifest says {manifest['live']}"
            )
        buffer.added = manifest["added"]
        return buffer
