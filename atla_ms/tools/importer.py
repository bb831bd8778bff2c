"""Turn any mesh file trimesh can read (OBJ, STL, PLY, GLB, ...) into a catalog tool.

Every check that can fail does so before anything is written, with a one-line
:class:`ToolError` naming the problem and the fix; the tool directory itself is written by
:func:`atla_ms.tools.tooldir.write_tool`, which moves it into place only when complete.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import trimesh

from atla_ms.tools.convex import DecompositionError
from atla_ms.tools.library import SPLITS, Tool, ToolError, builtin_tools_dir, catalog, user_tools_dir
from atla_ms.tools.tooldir import write_tool

#: Sizes (longest side, metres) a tabletop tool can sensibly have.
MIN_SIZE, MAX_SIZE = 0.01, 1.0
NAME_PATTERN = re.compile(r"^[a-z0-9][a-z0-9_-]{0,63}$")


def _read_mesh(path: Path) -> trimesh.Trimesh:
    if not path.is_file():
        raise ToolError(f"cannot import {path}: no such file")
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)  # processing would hide NaNs
    except Exception as exc:  # trimesh raises many types for unreadable input
        raise ToolError(
            f"cannot import {path}: not a mesh file trimesh can read ({type(exc).__name__}: {exc})"
        ) from exc
    if not isinstance(loaded, trimesh.Trimesh):
        raise ToolError(f"cannot import {path}: the file holds no triangle mesh")
    return loaded


def _check_finite(mesh: trimesh.Trimesh, path: Path) -> None:
    if len(mesh.faces) == 0 or len(mesh.vertices) == 0:
        raise ToolError(f"cannot import {path}: the file holds no triangles (it is empty or not a mesh)")
    if not np.all(np.isfinite(mesh.vertices)):
        raise ToolError(f"cannot import {path}: the mesh has NaN or infinite vertex coordinates; fix the file")
    mesh.process(validate=True)


def _repair(mesh: trimesh.Trimesh, path: Path) -> trimesh.Trimesh:
    """Close small holes and fix winding; a mesh that stays open is refused."""
    mesh = mesh.copy()
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if not mesh.is_watertight:
        trimesh.repair.fill_holes(mesh)
    trimesh.repair.fix_normals(mesh)
    if not mesh.is_watertight:
        raise ToolError(
            f"cannot import {path}: the mesh is not watertight and could not be repaired; "
            "close its holes (e.g. in Blender: 3D-Print toolbox) and retry"
        )
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def _resting_pose(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Lay the mesh in its most probable stable pose, long side along x, on z = 0."""
    try:
        transforms, probabilities = trimesh.poses.compute_stable_poses(mesh, n_samples=1, threshold=0.0)
        if len(transforms):
            mesh = mesh.copy()
            mesh.apply_transform(transforms[int(np.argmax(probabilities))])
    except Exception:  # a pose search failure is not fatal: keep the file's orientation
        pass
    xy = mesh.vertices[:, :2] - mesh.vertices[:, :2].mean(0)
    _, vecs = np.linalg.eigh(xy.T @ xy)
    major = vecs[:, -1]
    mesh.apply_transform(trimesh.transformations.rotation_matrix(-math.atan2(major[1], major[0]), [0, 0, 1]))
    mesh.apply_translation([0.0, 0.0, -mesh.bounds[0][2]])
    return mesh


def import_mesh(
    path: str | Path,
    name: str,
    *,
    scale: float = 1.0,
    mass: float = 0.3,
    split: str = "train",
    tools_dir: str | Path | None = None,
    keep_orientation: bool = False,
) -> Tool:
    """Import a mesh file as tool ``name`` into the user tool directory and return it."""
    path = Path(path).expanduser()
    root = Path(tools_dir).expanduser() if tools_dir else user_tools_dir()
    if not NAME_PATTERN.match(name):
        raise ToolError(f"invalid tool name {name!r}: use lower-case letters, digits, '-' and '_' (up to 64)")
    if split not in SPLITS:
        raise ToolError(f"invalid split {split!r}: use one of {', '.join(SPLITS)}")
    if not (math.isfinite(scale) and scale > 0):
        raise ToolError(f"invalid --scale {scale}: use a positive number (metres per file unit)")
    if not (math.isfinite(mass) and mass > 0):
        raise ToolError(f"invalid --mass {mass}: use a positive number of kg")
    if name in catalog(root):
        where = "the built-in library" if (builtin_tools_dir() / name).is_dir() else str(root)
        raise ToolError(f"a tool named {name!r} already exists in {where}; choose another --name")

    mesh = _read_mesh(path)
    _check_finite(mesh, path)
    if float(np.min(mesh.extents)) <= 1e-6 * max(float(np.max(mesh.extents)), 1e-12):
        raise ToolError(f"cannot import {path}: the mesh is flat (zero volume); give it thickness")
    mesh.apply_scale(scale)
    size = float(np.max(mesh.extents))
    if not (MIN_SIZE <= size <= MAX_SIZE):
        raise ToolError(
            f"cannot import {path}: longest side is {size:.4g} m after scaling by {scale:g}, "
            f"outside {MIN_SIZE}-{MAX_SIZE} m; "
            "pass --scale to convert the file's units to metres (e.g. --scale 0.001 for millimetres)"
        )
    mesh = _repair(mesh, path)
    if abs(mesh.volume) < (MIN_SIZE**3) * 1e-3:
        raise ToolError(f"cannot import {path}: the mesh encloses no volume (flat or degenerate); give it thickness")
    if not keep_orientation:
        mesh = _resting_pose(mesh)
    else:
        mesh.apply_translation([0.0, 0.0, -mesh.bounds[0][2]])

    try:
        return write_tool(
            mesh,
            name=name,
            split=split,
            mass=mass,
            source="imported",
            root=root,
            extra_meta={"source_file": path.name, "scale": scale},
        )
    except DecompositionError as exc:
        raise ToolError(
            f"cannot import {path}: convex decomposition failed ({exc}); simplify or repair the mesh"
        ) from exc
