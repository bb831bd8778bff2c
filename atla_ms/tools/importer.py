"""Turn any mesh file trimesh can read (OBJ, STL, PLY, GLB, ...) into a catalog tool.

Every check that can fail does so before anything is written, with a one-line
:class:`ToolError` naming the problem and the fix; the tool directory itself is written by
:func:`atla_ms.tools.tooldir.write_tool`, which moves it into place only when complete.
"""

from __future__ import annotations

import math
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from atla_ms.tools.convex import DecompositionError
from atla_ms.tools.library import SPLITS, Tool, ToolError, builtin_tools_dir, catalog, user_tools_dir
from atla_ms.tools.preview import render_preview
from atla_ms.tools.solid import make_solid
from atla_ms.tools.tooldir import write_tool

#: Sizes (longest side, metres) a tabletop tool can sensibly have.
MIN_SIZE, MAX_SIZE = 0.01, 1.0
#: ``--units``: metres per file unit.
UNITS = {"mm": 0.001, "cm": 0.01, "m": 1.0, "in": 0.0254}
UNIT_NAMES = {"mm": "millimetres", "cm": "centimetres", "m": "metres", "in": "inches"}
NAME_PATTERN = re.compile(r"^[a-z0-9][a-z0-9_-]{0,63}$")


def _read_mesh(path: Path) -> trimesh.Trimesh:
    if path.is_dir():
        raise ToolError(f"cannot import {path}: it is a folder; give one mesh file in it (OBJ, STL, PLY, GLB, ...)")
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
    bad = np.flatnonzero(~np.all(np.isfinite(mesh.vertices), axis=1))
    if len(bad):
        shown = ", ".join(str(i) for i in bad[:5]) + (", ..." if len(bad) > 5 else "")
        raise ToolError(
            f"cannot import {path}: {len(bad)} of its {len(mesh.vertices)} vertices have NaN or infinite "
            f"coordinates (vertex {shown}, counting from 0); fix the file"
        )
    mesh.process(validate=True)


def suggest_units(longest_side_in_file_units: float) -> str | None:
    """The unit a file of this size was most likely written in: the one that makes the tool
    closest to a hand tool's 25 cm (on a log scale) among those that fit the size limits."""
    fits = {u: s for u, s in UNITS.items() if MIN_SIZE <= longest_side_in_file_units * s <= MAX_SIZE}
    if not fits:
        return None
    return min(fits, key=lambda u: abs(math.log(longest_side_in_file_units * fits[u] / 0.25)))


def _check_size(mesh: trimesh.Trimesh, path: Path, scale: float) -> None:
    size = float(np.max(mesh.extents))
    if MIN_SIZE <= size <= MAX_SIZE:
        return
    unit = suggest_units(size / scale)
    hint = (
        f"the file looks like it is in {UNIT_NAMES[unit]}: pass --units {unit} (--scale {UNITS[unit]:g})"
        if unit is not None
        else "pass --scale to convert the file's units to metres (e.g. --scale 0.001 for millimetres)"
    )
    raise ToolError(
        f"cannot import {path}: longest side is {size:.4g} m after scaling by {scale:g}, "
        f"outside {MIN_SIZE}-{MAX_SIZE} m; {hint}"
    )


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


@dataclass(frozen=True)
class ImportPlan:
    """What an import made, or would make (``--dry-run``)."""

    tool: Tool
    """The tool as written (for a dry run: written in a scratch folder, since removed)."""
    bodies: int
    """Closed parts the file held; more than one were fused into one solid."""
    preview: Path | None
    dry_run: bool


def scale_for(scale: float | None, units: str | None) -> float:
    """Metres per file unit from ``--scale`` or ``--units`` (not both); 1 when neither."""
    if units is not None and scale is not None:
        raise ToolError("give --units or --scale, not both")
    if units is not None:
        if units not in UNITS:
            raise ToolError(f"unknown --units {units!r}: use one of {', '.join(UNITS)}")
        return UNITS[units]
    return 1.0 if scale is None else scale


def import_mesh(
    path: str | Path,
    name: str,
    *,
    scale: float | None = None,
    units: str | None = None,
    mass: float = 0.3,
    split: str = "train",
    tools_dir: str | Path | None = None,
    keep_orientation: bool = False,
    dry_run: bool = False,
    preview: Path | None = None,
) -> ImportPlan:
    """Import a mesh file as tool ``name`` into the user tool directory. ``dry_run`` makes
    the tool in a scratch folder (its preview PNG at ``preview``, default ``NAME-preview.png``)
    and writes no tool."""
    scale = scale_for(scale, units)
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
    _check_size(mesh, path, scale)
    solid = make_solid(mesh, str(path))
    mesh = solid.mesh
    if abs(mesh.volume) < (MIN_SIZE**3) * 1e-3:
        raise ToolError(f"cannot import {path}: the mesh encloses no volume (flat or degenerate); give it thickness")
    if not keep_orientation:
        mesh = _resting_pose(mesh)
    else:
        mesh.apply_translation([0.0, 0.0, -mesh.bounds[0][2]])

    meta = {"source_file": path.name, "scale": scale, "bodies": solid.bodies}
    try:
        if not dry_run:
            tool = write_tool(mesh, name=name, split=split, mass=mass, source="imported", root=root, extra_meta=meta)
            return ImportPlan(tool, solid.bodies, None, False)
        with tempfile.TemporaryDirectory(prefix="atla-ms-dry-run-") as scratch:
            tool = write_tool(
                mesh, name=name, split=split, mass=mass, source="imported", root=Path(scratch), extra_meta=meta
            )
            shown = render_preview(tool, Path(preview or f"{name}-preview.png"))
            return ImportPlan(tool, solid.bodies, shown, True)
    except DecompositionError as exc:
        raise ToolError(
            f"cannot import {path}: convex decomposition failed ({exc}); simplify or repair the mesh"
        ) from exc
