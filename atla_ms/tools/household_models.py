"""Procedural models of the kitchen and household tools of the library (see
:mod:`atla_ms.tools.procedural`), each a function returning its watertight mesh in a stable
resting pose on z = 0."""

from __future__ import annotations

import numpy as np
import trimesh

from atla_ms.tools.shapes import (
    arc,
    box,
    cylinder,
    difference,
    frustum,
    grip,
    hull,
    intersection,
    prism,
    ring,
    sphere,
    tube,
    union,
)


def hollow_bowl(center, rx: float, ry: float, depth: float, wall: float) -> trimesh.Trimesh:
    """An open bowl (spoon, ladle, wok): the lower half of an ellipsoidal shell, rim at center z."""
    cx, cy, cz = center
    outer = sphere((cx, cy, cz), 1.0, (rx, ry, depth))
    inner = sphere((cx, cy, cz + 1e-4), 1.0, (rx - wall, ry - wall, depth - wall))
    lower = box((4 * rx, 4 * ry, depth + 0.001), (cx, cy, cz - depth / 2 + 0.0005))
    return intersection(difference(outer, [inner]), lower)


def whisk() -> trimesh.Trimesh:
    r = 0.012
    handle = frustum((0.0, 0.0, 0.04), 0.011, (0.12, 0.0, 0.04), r, 10)
    parts: list = [handle, sphere((0.0, 0.0, 0.04), 0.011)]
    for k in range(4):  # loops in four planes about the long axis, a wire cage
        phi = k * np.pi / 4
        pts = []
        for u in np.linspace(0, np.pi, 13):
            x = 0.12 + 0.15 * np.sin(u / 2) ** 0.9
            w = 0.04 * np.sin(u)
            pts.append((x, w * np.cos(phi), 0.04 + w * np.sin(phi)))
        pts2 = [(x, -y, 2 * 0.04 - zz) for (x, y, zz) in pts]
        parts += tube(pts, 0.0018, 8) + tube(pts2[::-1], 0.0018, 8)
    return union(parts)


def banana() -> trimesh.Trimesh:
    n = 12
    pts = arc((0.0, -0.15, 0.0), 0.15, np.pi / 2 + 0.85, np.pi / 2 - 0.85, n)
    taper = 0.019 * np.sin(np.linspace(0.12, np.pi - 0.12, n)) ** 0.5
    pts[:, 2] = taper.max()
    body = tube(pts, taper, 10)
    stem = cylinder(pts[-1], pts[-1] + np.array([0.02, -0.012, 0.0]), 0.005, 8)
    return union([*body, stem])


def fork() -> trimesh.Trimesh:
    t = 0.004
    handle = prism([(0.0, -0.008), (0.12, -0.005), (0.14, -0.004), (0.14, 0.004), (0.12, 0.005), (0.0, 0.008)], 0.0, t)
    head = prism([(0.14, -0.004), (0.16, -0.012), (0.17, -0.012), (0.17, 0.012), (0.16, 0.012), (0.14, 0.004)], 0.0, t)
    tines = [box((0.04, 0.003, t), (0.19, y, t / 2)) for y in (-0.0105, -0.0035, 0.0035, 0.0105)]
    return union([handle, head, *tines])


def spoon() -> trimesh.Trimesh:
    depth = 0.012
    handle = prism(
        [(0.0, -0.007), (0.12, -0.004), (0.13, -0.004), (0.13, 0.004), (0.12, 0.004), (0.0, 0.007)],
        depth - 0.004,
        depth,
    )
    bowl = hollow_bowl((0.157, 0.0, depth), 0.03, 0.021, depth, 0.0025)
    return union([handle, bowl])


def knife() -> trimesh.Trimesh:
    handle = box((0.10, 0.02, 0.014), (0.05, 0.0, 0.007))
    bolster = box((0.01, 0.024, 0.016), (0.105, 0.0, 0.008))
    blade = prism([(0.105, -0.012), (0.19, -0.012), (0.225, 0.0), (0.23, 0.008), (0.105, 0.01)], 0.0055, 0.0085)
    return union([handle, bolster, blade])


def spatula() -> trimesh.Trimesh:
    handle = grip(0.15, 0.011, 0.0, z=0.022)
    neck = hull(
        [
            (0.14, -0.006, 0.018),
            (0.14, 0.006, 0.018),
            (0.14, -0.006, 0.026),
            (0.14, 0.006, 0.026),
            (0.2, -0.01, 0.0),
            (0.2, 0.01, 0.0),
            (0.2, -0.01, 0.004),
            (0.2, 0.01, 0.004),
        ]
    )
    blade = prism([(0.195, -0.03), (0.29, -0.038), (0.295, 0.0), (0.29, 0.038), (0.195, 0.03)], 0.0, 0.003)
    return union([handle, neck, blade])


def scissors() -> trimesh.Trimesh:
    z = 0.004
    parts: list = [cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 0.009), 0.005)]
    for s in (-1, 1):
        zz = z + (0.001 if s > 0 else -0.001)
        parts.append(
            prism(
                [(-0.005, s * 0.0), (0.11, s * 0.0015), (0.12, s * 0.0), (0.0, s * -0.01)][::-s],
                zz - 0.0015,
                zz + 0.0015,
            )
        )
        parts.append(
            hull(
                [
                    (-0.03, s * 0.012, zz - 0.002),
                    (-0.03, s * 0.012, zz + 0.002),
                    (0.0, s * 0.002, zz - 0.002),
                    (0.0, s * 0.002, zz + 0.002),
                    (0.0, s * 0.007, zz - 0.002),
                    (0.0, s * 0.007, zz + 0.002),
                ]
            )
        )
        parts += ring((-0.05, s * 0.02, zz), 0.018, 0.004)  # finger loops
    return union(parts)


def wok() -> trimesh.Trimesh:
    depth = 0.055
    bowl = hollow_bowl((0.0, 0.0, depth), 0.11, 0.11, depth, 0.004)
    foot = cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 0.006), 0.04, 20)  # flat bottom it rests on
    handle = frustum((0.1, 0.0, depth - 0.005), 0.011, (0.27, 0.0, depth + 0.03), 0.014, 8)
    return union([bowl, foot, handle])


def faucet() -> trimesh.Trimesh:
    r = 0.016
    flange = box((0.008, 0.06, 0.06), (0.0, 0.0, 0.03))  # square mounting flange, stands on its edge
    body = cylinder((0.0, 0.0, 0.03), (0.11, 0.0, 0.03), r, 16)
    spout = arc((0.09, 0.045, 0.03), 0.045, -np.pi / 2 + 0.3, np.pi * 0.75, 10)
    aerator = cylinder(spout[-1], spout[-1] + np.array([0.012, -0.014, 0.0]), 0.011, 14)  # flat spout head
    lever = box((0.05, 0.012, 0.01), (0.05, -0.025, 0.045), yaw=-0.4)
    return union([flange, body, *tube(spout, 0.008, 12), aerator, lever])


def dustpan() -> trimesh.Trimesh:
    pan = prism([(0.0, -0.11), (0.2, -0.1), (0.2, 0.1), (0.0, 0.11)], 0.0, 0.003)
    back = box((0.004, 0.2, 0.045), (0.2, 0.0, 0.0225))
    sides = [
        hull(
            [
                (0.02, s * 0.108, 0.0),
                (0.2, s * 0.1, 0.0),
                (0.2, s * 0.1, 0.045),
                (0.02, s * 0.104, 0.0),
                (0.2, s * 0.096, 0.0),
                (0.2, s * 0.096, 0.045),
            ]
        )
        for s in (-1, 1)
    ]
    handle = frustum((0.2, 0.0, 0.02), 0.013, (0.31, 0.0, 0.03), 0.011, 8)
    return union([pan, back, *sides, handle])


def ladle() -> trimesh.Trimesh:
    depth = 0.03
    bowl = hollow_bowl((0.0, 0.0, depth), 0.042, 0.042, depth, 0.0025)
    handle = tube(
        [(0.038, 0.0, depth - 0.003), (0.08, 0.0, depth + 0.012), (0.25, 0.0, depth + 0.03), (0.27, 0.0, depth + 0.02)],
        0.0045,
        10,
    )
    hook = ring((0.285, 0.0, depth + 0.02), 0.015, 0.0045)  # the hanging loop
    return union([bowl, *handle, *hook])


def tongs() -> trimesh.Trimesh:
    z = 0.008
    parts: list = tube(arc((0.0, 0.0, z), 0.018, np.pi / 2, 3 * np.pi / 2, 9), 0.004, 10)  # spring loop at the hinge
    for s in (-1, 1):
        parts += tube([(0.0, s * 0.018, z), (0.12, s * 0.026, z), (0.2, s * 0.02, z)], 0.004, 10)
        parts.append(box((0.05, 0.004, 0.016), (0.22, s * 0.017, z)))  # flat gripping paddles
    return union(parts)


def wineglass() -> trimesh.Trimesh:
    foot = cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 0.004), 0.035, 24)
    stem = frustum((0.0, 0.0, 0.003), 0.006, (0.0, 0.0, 0.09), 0.004, 12)
    outer = sphere((0.0, 0.0, 0.13), 1.0, (0.042, 0.042, 0.05))
    inner = sphere((0.0, 0.0, 0.132), 1.0, (0.04, 0.04, 0.048))
    cut = box((0.2, 0.2, 0.2), (0.0, 0.0, 0.165 + 0.1))  # open the bowl: narrower at the top than at its widest
    bowl = difference(outer, [inner, cut])
    return union([foot, stem, bowl])


def shoehorn() -> trimesh.Trimesh:
    # A curved trough (a strip of a cylindrical shell, 3.5 mm thick) that flares toward the tip,
    # built from small convex shell patches so that the concave inside stays open.
    xs = np.linspace(0.0, 0.19, 9)
    angles = np.linspace(-1.1, 1.1, 7)
    half_width = lambda x: (0.028 + 0.02 * (x / 0.19) ** 1.5) / 1.8  # noqa: E731
    patches = []
    for x0, x1 in zip(xs[:-1], xs[1:]):
        for a0, a1 in zip(angles[:-1], angles[1:]):
            pts = [
                (x, half_width(x) * np.sin(a) * rad / 0.03, 0.034 - rad * np.cos(a))
                for x in (x0, x1)
                for a in (a0, a1)
                for rad in (0.03, 0.0335)
            ]
            patches.append(hull(pts))
    eyelet = difference(
        cylinder((-0.012, 0.0, 0.0), (-0.012, 0.0, 0.0035), 0.014, 20),
        [cylinder((-0.015, 0.0, -0.01), (-0.015, 0.0, 0.02), 0.005, 12)],
    )
    return union([*patches, eyelet])
