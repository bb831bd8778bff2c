"""Convex decomposition of tool meshes with coacd, run by us rather than by SAPIEN at load time.

SAPIEN's own ``decomposition="coacd"`` runs in a subprocess and, when anything goes wrong,
leaves the actor with no collision at all and no error. Decomposing here, once, and shipping
the parts lets every failure surface as an exception at import time.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import trimesh


class DecompositionError(RuntimeError):
    """coacd failed or returned no usable convex part."""


@dataclass(frozen=True)
class DecompositionConfig:
    """coacd settings; the defaults trade a few more parts for thin features that stay solid."""

    threshold: float = 0.04
    """Concavity threshold: lower keeps more detail (and gives more parts)."""
    max_convex_hull: int = 24
    """Upper bound on the number of parts, which bounds the physics cost of a tool."""
    resolution: int = 2000
    """Sampling resolution of coacd's concavity metric."""
    seed: int = 0
    """coacd's random seed: fixed so that regenerating the library gives the same files."""


def _run_coacd(
    vertices: np.ndarray, faces: np.ndarray, config: DecompositionConfig
) -> list[tuple[np.ndarray, np.ndarray]]:
    import coacd

    coacd.set_log_level("error")
    # preprocess_mode="off": inputs are closed manifolds already (the importer repairs or
    # rejects them), and coacd's own manifold check can abort the process on thin parts.
    return coacd.run_coacd(
        coacd.Mesh(vertices, faces),
        threshold=config.threshold,
        max_convex_hull=config.max_convex_hull,
        resolution=config.resolution,
        preprocess_mode="off",
        seed=config.seed,
    )


def decompose(
    mesh: trimesh.Trimesh, config: DecompositionConfig = DecompositionConfig(), timeout: float | None = None
) -> list[trimesh.Trimesh]:
    """Split a closed mesh into convex parts; raise :class:`DecompositionError` if that fails.

    coacd runs in a child process: its C++ assertions abort the whole process, which must
    not take the caller (an importer, a test session) down with it. The time limit defaults
    to ``$ATLA_MS_COACD_TIMEOUT`` seconds, or 600.
    """
    timeout = float(os.environ.get("ATLA_MS_COACD_TIMEOUT", 600)) if timeout is None else timeout
    with tempfile.TemporaryDirectory(prefix="atla-ms-coacd-") as tmp:
        src, dst = Path(tmp) / "mesh.npz", Path(tmp) / "parts.npz"
        np.savez(
            src,
            vertices=np.asarray(mesh.vertices, np.float64),
            faces=np.asarray(mesh.faces, np.int64),
            config=json.dumps(asdict(config)),
        )
        try:
            proc = subprocess.run(
                [sys.executable, "-m", "atla_ms.tools.convex", str(src), str(dst)],
                capture_output=True,
                text=True,
                timeout=timeout,
            )
        except subprocess.TimeoutExpired as exc:
            raise DecompositionError(
                f"coacd took longer than {timeout:g} s; simplify the mesh or raise ATLA_MS_COACD_TIMEOUT"
            ) from exc
        if proc.returncode != 0 or not dst.exists():
            detail = (proc.stderr.strip().splitlines() or [f"exit code {proc.returncode}"])[-1][:300]
            raise DecompositionError(f"coacd failed: {detail}")
        with np.load(dst) as data:
            count = int(data["count"])
            result = [(data[f"v{i}"], data[f"f{i}"]) for i in range(count)]
    parts = []
    for vertices, faces in result:
        part = trimesh.Trimesh(vertices, faces, process=True)
        if len(part.vertices) >= 4 and part.volume > 1e-12:
            parts.append(part.convex_hull)
    if not parts:
        raise DecompositionError("coacd returned no convex part with volume")
    # Order parts deterministically (coacd's order can depend on threading).
    parts.sort(key=lambda p: tuple(np.round(p.centroid, 6)) + (round(float(p.volume), 12),))
    return parts


def _main(src: str, dst: str) -> None:
    with np.load(src) as data:
        config = DecompositionConfig(**json.loads(str(data["config"])))
        result = _run_coacd(data["vertices"], data["faces"], config)
    arrays = {"count": np.array(len(result))}
    for i, (vertices, faces) in enumerate(result):
        arrays[f"v{i}"], arrays[f"f{i}"] = np.asarray(vertices), np.asarray(faces)
    np.savez(dst, **arrays)


if __name__ == "__main__":
    _main(*sys.argv[1:3])
