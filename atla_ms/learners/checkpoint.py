"""Checkpoints: everything needed to resume, written atomically, validated when loaded.

A checkpoint is one ``torch.save`` file of tensors and plain Python values (loadable with
``weights_only=True``): networks, target networks, optimisers including the meta optimiser,
generator states, counters, the run's config and what the networks were built for (method, task,
observation spec, embedding size, encoder). Replay buffers optionally go beside it, in a folder
that each checkpoint extends (:mod:`atla_ms.learners.buffer_store`).
"""

from __future__ import annotations

from pathlib import Path

import torch

from atla_ms.atomic import atomic_file
from atla_ms.errors import CheckpointError
from atla_ms.learners.buffer_store import read_episodes
from atla_ms.learners.buffers import ReplayBuffer

FORMAT = 1


def save_checkpoint(path: Path, state: dict) -> Path:
    with atomic_file(path) as tmp:
        torch.save({"format": FORMAT, **state}, tmp)
    return Path(path)


def load_checkpoint(path: Path, expect: dict | None = None) -> dict:
    """Load and check that the identity fields in ``expect`` (method, task, ...) match."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(
            f"no checkpoint at {path}: train first ('atla-ms train ...') or point at a run directory that has one"
        )
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for a broken file
        raise CheckpointError(
            f"cannot read checkpoint {path} ({type(exc).__name__}); it is broken or not an atla-ms checkpoint"
        ) from exc
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not an atla-ms checkpoint of format {FORMAT}")
    mismatches = [
        f"{k}: checkpoint has {state.get('identity', {}).get(k)!r}, expected {v!r}"
        for k, v in (expect or {}).items()
        if state.get("identity", {}).get(k) != v
    ]
    if mismatches:
        raise CheckpointError(f"checkpoint {path} was made for something else ({'; '.join(mismatches)})")
    return state


def load_legacy_buffer(path: Path, buffer: ReplayBuffer) -> ReplayBuffer:
    """A ``buffer.npz`` of runs made before buffers were saved incrementally (same layout as
    one segment of :mod:`atla_ms.learners.buffer_store`)."""
    buffer.clear()
    for episode in read_episodes(path):
        buffer.add(episode)
    return buffer
