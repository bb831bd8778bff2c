"""Primitive solids the procedural tools are assembled from.

Every helper returns a watertight ``trimesh.Trimesh`` in metres. Tools are modelled lying
in their resting pose on a table: x along the tool's long axis, y across it, z up.
Parts may overlap; :func:`union` fuses them into one watertight solid.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh

#: Facets around round parts: enough to look round at 128x128, few enough to keep files small.
SECTIONS = 20


def _as3(p: Sequence[float]) -> np.ndarray:
    return np.asarray(p, dtype=np.float64).reshape(3)


def box(extents: Sequence[float], center: Sequence[float] = (0, 0, 0), yaw: float = 0.0) -> trimesh.Trimesh:
    """An axis-aligned box (optionally turned about z by ``yaw`` radians) centred at ``center``."""
    transform = trimesh.transformations.rotation_matrix(yaw, [0, 0, 1])
    transform[:3, 3] = _as3(center)
    return trimesh.creation.box(extents=_as3(extents), transform=transform)


def hull(points: Sequence[Sequence[float]]) -> trimesh.Trimesh:
    """The convex hull of a point set: wedges, bevels, tapered blades."""
    return trimesh.convex.convex_hull(np.asarray(points, dtype=np.float64))


def _circle(center: np.ndarray, axis: np.ndarray, radius: float, sections: int) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    angles = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    return center + radius * (np.outer(np.cos(angles), u) + np.outer(np.sin(angles), v))


def frustum(
    p0: Sequence[float], r0: float, p1: Sequence[float], r1: float, sections: int = SECTIONS
) -> trimesh.Trimesh:
    """A (truncated) cone from ``p0`` with radius ``r0`` to ``p1`` with radius ``r1``."""
    a, b = _as3(p0), _as3(p1)
    axis = b - a
    return hull(np.vstack([_circle(a, axis, r0, sections), _circle(b, axis, r1, sections)]))


def cylinder(p0: Sequence[float], p1: Sequence[float], radius: float, sections: int = SECTIONS) -> trimesh.Trimesh:
    """A cylinder between two points; ``sections=6`` gives a hexagonal (non-rolling) handle."""
    return frustum(p0, radius, p1, radius, sections)


def sphere(center: Sequence[float], radius: float, scale: Sequence[float] = (1, 1, 1)) -> trimesh.Trimesh:
    """A sphere, or an ellipsoid when ``scale`` differs from one on some axis."""
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=radius)
    mesh.apply_scale(_as3(scale))
    mesh.apply_translation(_as3(center))
    return mesh


def tube(
    points: Sequence[Sequence[float]], radius: float | Sequence[float], sections: int = 14
) -> list[trimesh.Trimesh]:
    """A round rod along a polyline (bent handles, hooks, wires), radius per point or constant."""
    pts = np.asarray(points, dtype=np.float64)
    radii = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(pts),))
    parts = [frustum(pts[i], radii[i], pts[i + 1], radii[i + 1], sections) for i in range(len(pts) - 1)]
    # Spheres at every point round off elbows and ends, so consecutive frusta fuse without gaps.
    parts += [sphere(pts[i], radii[i]) for i in range(len(pts))]
    return parts


def arc(
    center: Sequence[float], radius: float, start: float, stop: float, n: int = 12, z: float | None = None
) -> np.ndarray:
    """Points on a circular arc in a horizontal plane (angles in radians, counter-clockwise)."""
    c = _as3(center)
    angles = np.linspace(start, stop, n)
    pts = np.stack(
        [c[0] + radius * np.cos(angles), c[1] + radius * np.sin(angles), np.full(n, c[2] if z is None else z)], 1
    )
    return pts


def prism(polygon_xy: Sequence[Sequence[float]], z0: float, z1: float) -> trimesh.Trimesh:
    """A flat part: a (possibly non-convex) outline in the xy plane extruded from z0 to z1."""
    from shapely.geometry import Polygon

    outline = Polygon(np.asarray(polygon_xy, dtype=np.float64))
    if not outline.is_valid:
        raise ValueError("prism outline self-intersects")
    mesh = trimesh.creation.extrude_polygon(outline, height=z1 - z0)
    mesh.apply_translation([0.0, 0.0, z0])
    return mesh


def ring(center: Sequence[float], radius: float, wire: float, n: int = 16) -> list[trimesh.Trimesh]:
    """A closed horizontal loop of round wire (finger loops, box-end of a wrench)."""
    return tube(arc(center, radius, 0.0, 2.0 * np.pi, n + 1), wire)


def union(parts: Sequence[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Fuse overlapping parts into one watertight solid (manifold3d's boolean engine)."""
    flat: list[trimesh.Trimesh] = []
    for part in parts:
        flat.extend(part if isinstance(part, list) else [part])
    fused = trimesh.boolean.union(flat, engine="manifold")
    # Booleans can leave zero-volume slivers as separate bodies: drop them.
    bodies = fused.split(only_watertight=False)
    solid = [b for b in bodies if abs(b.volume) > 1e-10]
    return fused if len(solid) == len(bodies) else trimesh.util.concatenate(solid)


def difference(solid: trimesh.Trimesh, cutters: Sequence[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Cut holes and hollows (a bowl from an ellipsoid, a wrench's jaw)."""
    return trimesh.boolean.difference([solid, *cutters], engine="manifold")


def intersection(solid: trimesh.Trimesh, keep: trimesh.Trimesh) -> trimesh.Trimesh:
    """Keep only the part of ``solid`` inside ``keep`` (half of a shell, say)."""
    return trimesh.boolean.intersection([solid, keep], engine="manifold")


def grip(length: float, radius: float, x0: float = 0.0, z: float | None = None, sections: int = 8) -> trimesh.Trimesh:
    """A straight handle along +x from ``x0``; octagonal by default so that it does not roll."""
    zc = radius if z is None else z
    return cylinder((x0, 0, zc), (x0 + length, 0, zc), radius, sections)
