"""Writes that leave nothing half-written: a file or folder is staged beside its final path
and renamed into place only once complete, so a crash or an error leaves either the old
version or the new one, never a truncated file (checkpoints, caches, tool folders, videos)."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_file(path: str | Path) -> Iterator[Path]:
    """Yields a temporary path beside ``path`` (same suffix, so writers that go by it still
    work); on success it replaces ``path``, on any error it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".partial{path.suffix}", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it owner-only; a plain open() would not
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | Path, text: str) -> Path:
    with atomic_file(path) as tmp:
        tmp.write_text(text)
    return Path(path)


@contextmanager
def atomic_dir(path: str | Path, keep_existing: bool = False) -> Iterator[Path]:
    """Yields an empty staging folder beside ``path``; on success it becomes ``path``. An
    existing ``path`` is replaced, or, with ``keep_existing`` (a cache someone else finished
    first), kept and the staged copy dropped."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent))
    try:
        yield staging
        os.chmod(staging, 0o755)
        if path.exists() and keep_existing:
            shutil.rmtree(staging)
        elif path.exists():
            retired = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".old", dir=path.parent))
            os.replace(path, retired / path.name)
            os.replace(staging, path)
            shutil.rmtree(retired)
        else:
            try:
                os.replace(staging, path)
            except OSError:
                if not (keep_existing and path.exists()):
                    raise
                shutil.rmtree(staging)  # someone else finished first, between our check and rename
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
