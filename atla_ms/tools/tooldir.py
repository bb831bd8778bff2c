"""Package a closed mesh into a tool directory, atomically.

Shared by the built-in library generator and the mesh importer: centre the mesh on its centre
of mass, decompose it into convex parts, write the three files into a hidden temporary folder
beside the destination, and rename it into place only when everything succeeded. A failure at
any step leaves nothing behind.
"""

from __future__ import annotations

import colorsys
import hashlib
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh

from atla_ms.atomic import atomic_dir
from atla_ms.tools.convex import DecompositionConfig, decompose
from atla_ms.tools.library import COLLISION_FILE, META_FILE, VISUAL_FILE, Tool

#: Bumped whenever the directory format or the generator changes what it writes.
FORMAT_VERSION = 1


def default_color(name: str) -> tuple[float, float, float, float]:
    """A stable, saturated colour per tool name, so that tools are told apart in images."""
    hue = int(hashlib.sha256(name.encode()).hexdigest()[:8], 16) / 0xFFFFFFFF
    r, g, b = colorsys.hsv_to_rgb(hue, 0.65, 0.85)
    return (round(r, 4), round(g, 4), round(b, 4), 1.0)


def _obj_lines(mesh: trimesh.Trimesh, offset: int) -> list[str]:
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in np.asarray(mesh.vertices)]
    lines += [f"f {a + offset} {b + offset} {c + offset}" for a, b, c in np.asarray(mesh.faces) + 1]
    return lines


def write_obj(path: Path, meshes: Sequence[trimesh.Trimesh], object_prefix: str | None = None) -> None:
    """Plain OBJ with fixed number formatting: regenerating gives byte-identical files."""
    lines = ["# atla-ms tool mesh"]
    offset = 0
    for i, mesh in enumerate(meshes):
        if object_prefix is not None:
            lines.append(f"o {object_prefix}_{i:03d}")
        lines += _obj_lines(mesh, offset)
        offset += len(mesh.vertices)
    path.write_text("\n".join(lines) + "\n")


def write_tool(
    mesh: trimesh.Trimesh,
    name: str,
    split: str,
    mass: float,
    source: str,
    root: Path,
    *,
    overwrite: bool = False,
    decomposition: DecompositionConfig = DecompositionConfig(),
    extra_meta: dict | None = None,
) -> Tool:
    """Write ``root/name`` from a closed mesh in its resting pose (table at its lowest point)."""
    root.mkdir(parents=True, exist_ok=True)
    final = root / name
    if final.exists() and not overwrite:
        raise FileExistsError(final)
    mesh = mesh.copy()
    mesh.apply_translation(-mesh.center_mass)
    # Snap to the 1e-6 grid the files are written at, so that what is loaded is what was measured.
    mesh.vertices = np.round(mesh.vertices, 6)
    parts = [p for p in decompose(mesh, decomposition)]
    for p in parts:
        p.vertices = np.round(p.vertices, 6)

    extents = mesh.bounds[1] - mesh.bounds[0]
    meta = {
        "format_version": FORMAT_VERSION,
        "name": name,
        "split": split,
        "source": source,
        "dimensions": [round(float(e), 4) for e in extents],
        "mass": round(float(mass), 4),
        "volume": float(f"{mesh.volume:.6e}"),
        "num_convex_parts": len(parts),
        "rest_height": round(float(-mesh.bounds[0][2]), 6),
        "color": list(default_color(name)),
        **(extra_meta or {}),
    }

    with atomic_dir(final) as staging:
        write_obj(staging / VISUAL_FILE, [mesh])
        write_obj(staging / COLLISION_FILE, parts, object_prefix="part")
        (staging / META_FILE).write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
        Tool.from_directory(staging)  # fails loudly on anything we could not read back
    return Tool.from_directory(final)
