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
    episodes-<start>-<end>-<id>.npz    episodes start .. end - 1

The checkpoint file that goes with the buffer holds the same manifest, and its rename is the
commit point of both (see :class:`BufferStore`). Loading restores the live episodes in
order, so a resumed buffer samples exactly as the saved one would have.
"""

from __future__ import annotations

import json
import uuid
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


def _checked(manifest, where: Path) -> dict:
    try:
        checked = {"added": int(manifest["added"]), "live": int(manifest["live"]), "segments": []}
        for segment in manifest["segments"]:
            checked["segments"].append(
                {"file": str(segment["file"]), "start": int(segment["start"]), "end": int(segment["end"])}
            )
    except (ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(
            f"the replay-buffer manifest of {where} is damaged ({type(exc).__name__}: {exc}); "
            f"delete {where} to resume without the replay buffer"
        ) from exc
    return checked


class BufferStore:
    """One buffer's folder (``checkpoints/buffer`` of a run).

    A checkpoint is three steps: :meth:`save` writes the new segment and returns the manifest
    that names it; the caller stores that manifest inside its checkpoint file (whose atomic
    rename commits model and buffer together); :meth:`commit` then writes ``manifest.json``
    and removes the files no manifest names. A crash at any point leaves the last committed
    checkpoint's segments in place, so resuming from it restores exactly its buffer.
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)

    def exists(self) -> bool:
        return (self.folder / MANIFEST).is_file()

    def manifest(self) -> dict | None:
        """The committed ``manifest.json``, if any."""
        if not self.exists():
            return None
        try:
            manifest = json.loads((self.folder / MANIFEST).read_text())
        except ValueError as exc:
            raise CheckpointError(
                f"{self.folder / MANIFEST} is damaged ({exc}); delete {self.folder} to resume without the replay buffer"
            ) from exc
        return _checked(manifest, self.folder)

    def save(self, buffer: ReplayBuffer, previous: dict | None = None) -> dict:
        """Write the episodes added since ``previous`` (the manifest of the last checkpoint;
        None: nothing saved yet, whatever the folder holds) as one segment; returns the new
        manifest, not yet committed."""
        live = len(buffer.episodes)
        live_start = buffer.added - live
        manifest = previous
        if manifest is None or manifest["added"] > buffer.added:  # nothing saved, or another buffer's
            manifest = {"added": live_start, "segments": []}
        start = max(manifest["added"], live_start)
        segments = [s for s in manifest["segments"] if s["end"] > live_start]
        if start < buffer.added:
            # A unique name: a segment never overwrites one that a committed manifest names.
            name = f"episodes-{start:09d}-{buffer.added:09d}-{uuid.uuid4().hex[:8]}.npz"
            write_episodes(self.folder / name, list(buffer.episodes)[start - live_start :])
            segments.append({"file": name, "start": start, "end": buffer.added})
        return {"added": buffer.added, "live": live, "segments": segments}

    def commit(self, manifest: dict) -> None:
        """Make ``manifest`` the folder's own and drop every segment it does not name
        (evicted episodes, a dead attempt's segments, staging files of a killed write)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        write_text_atomic(self.folder / MANIFEST, json.dumps(manifest, indent=1))
        named = {s["file"] for s in manifest["segments"]}
        for stale in [*self.folder.glob("episodes-*.npz"), *self.folder.glob(".episodes-*.partial.npz")]:
            if stale.name not in named:
                stale.unlink(missing_ok=True)

    def load(self, buffer: ReplayBuffer, manifest: dict | None = None) -> ReplayBuffer:
        """Replace ``buffer``'s episodes with the live ones of ``manifest`` (default: the
        committed one)."""
        manifest = self.manifest() if manifest is None else _checked(manifest, self.folder)
        if manifest is None:
            raise CheckpointError(f"no replay buffer saved in {self.folder} (no {MANIFEST})")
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
