"""Procedural models of the paper's 36 tools (App. A1), at real-world proportions.

No public mesh set of these tools can be fetched, so each tool is assembled from primitive
solids (:mod:`atla_ms.tools.shapes`) with the features its descriptions talk about: a
hammer's heavy head and claw, a crowbar's hooked end, a trowel's blade on an offset neck, a
wineglass's foot, stem and bowl. Every tool is built lying (or standing) in a stable resting
pose on a table at z = 0, long axis along x.

Sizes are those of a real hand-held specimen. Tools that come in many sizes are modelled as
the hand-sized variant that a tabletop arm with an 8 cm gripper can handle (a hatchet for the
axe, a camping shovel for the shovel, a small wok); the longest tool is 0.40 m.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import trimesh

from atla_ms.tools.shapes import (
    arc,
    box,
    cylinder,
    difference,
    frustum,
    hull,
    intersection,
    prism,
    ring,
    sphere,
    tube,
    union,
)

#: Test tools of the paper's split; the other 27 are for training.
TEST_TOOLS = ("crowbar", "paintroller", "plier", "hammer", "spoon", "scissors", "faucet", "trowel", "wineglass")


@dataclass(frozen=True)
class ToolSpec:
    """How to build one library tool and what it weighs in the real world."""

    name: str
    build: Callable[[], trimesh.Trimesh]
    mass: float
    """Typical real-world mass in kg (tasks override it with their own, see the task specs)."""
    note: str
    """Which real specimen the model follows."""

    @property
    def split(self) -> str:
        return "test" if self.name in TEST_TOOLS else "train"


# --- shared parts ---------------------------------------------------------------------------


def _bowl(center, rx: float, ry: float, depth: float, wall: float) -> trimesh.Trimesh:
    """An open bowl (spoon, ladle, wok): the lower half of an ellipsoidal shell, rim at center z."""
    cx, cy, cz = center
    outer = sphere((cx, cy, cz), 1.0, (rx, ry, depth))
    inner = sphere((cx, cy, cz + 1e-4), 1.0, (rx - wall, ry - wall, depth - wall))
    lower = box((4 * rx, 4 * ry, depth + 0.001), (cx, cy, cz - depth / 2 + 0.0005))
    return intersection(difference(outer, [inner]), lower)


def _plier_body(nose: float, nose_width: float, open_angle: float, neck_bend: float = 0.0) -> list:
    """Two crossed handles, a pivot and a pair of jaws; shared by the four plier-like tools."""
    z = 0.006
    parts: list = [cylinder((0, 0, 0), (0, 0, 2 * z), 0.011)]  # pivot rivet
    for side in (-1.0, 1.0):
        a = side * open_angle / 2
        # handle: slightly curved grip running back from the pivot
        h = [(-0.01 * np.cos(a), side * 0.004, z)]
        for t in (0.04, 0.075, 0.11):
            h.append((-t, side * (0.006 + t * np.tan(abs(a) + 0.12)), z))
        parts += tube(h, [0.006, 0.0065, 0.0068, 0.006])
        # jaw: tapered nose ahead of the pivot, optionally bent (gooseneck)
        jaw_angle = neck_bend + side * open_angle / 2  # jaws open as the handles spread
        tip_dir = np.array([np.cos(jaw_angle), np.sin(jaw_angle)])
        base = np.array([0.008, side * nose_width * 0.25])
        tip = base + nose * tip_dir + np.array([0, side * 0.0015])
        w0, w1 = nose_width * 0.5, max(0.0025, nose_width * 0.12)
        parts.append(
            hull(
                [
                    (base[0], base[1] - w0 / 2, z - 0.005),
                    (base[0], base[1] + w0 / 2, z - 0.005),
                    (base[0], base[1] - w0 / 2, z + 0.005),
                    (base[0], base[1] + w0 / 2, z + 0.005),
                    (tip[0], tip[1] - w1 / 2, z - 0.003),
                    (tip[0], tip[1] + w1 / 2, z - 0.003),
                    (tip[0], tip[1] - w1 / 2, z + 0.003),
                    (tip[0], tip[1] + w1 / 2, z + 0.003),
                ]
            )
        )
    return parts


def _handle(
    length: float, radius: float, x0: float = 0.0, z: float | None = None, sections: int = 8
) -> trimesh.Trimesh:
    """A straight grip along +x from ``x0``; octagonal by default so that it does not roll."""
    zc = radius if z is None else z
    return cylinder((x0, 0, zc), (x0 + length, 0, zc), radius, sections)


# --- the 36 tools ---------------------------------------------------------------------------


def axe() -> trimesh.Trimesh:
    r = 0.016
    head = prism(
        [(0.30, -0.035), (0.345, -0.035), (0.355, 0.02), (0.385, 0.10), (0.28, 0.10), (0.30, 0.02)],
        r - 0.011,
        r + 0.011,
    )
    edge = hull(
        [
            (0.28, 0.10, r - 0.004),
            (0.385, 0.10, r - 0.004),
            (0.28, 0.106, r),
            (0.385, 0.106, r),
            (0.28, 0.10, r + 0.004),
            (0.385, 0.10, r + 0.004),
        ]
    )
    flare = sphere((0.0, 0.0, r + 0.002), 0.019, (1.0, 1.0, 0.95))  # flared end of the handle
    return union([_handle(0.36, r, 0.0), head, edge, flare])


def chisel() -> trimesh.Trimesh:
    r = 0.014
    handle = frustum((0, 0, r), r * 0.85, (0.11, 0, r), r, 10)
    ferrule = cylinder((0.105, 0, r), (0.125, 0, r), r * 0.8, 12)
    shank = box((0.12, 0.02, 0.006), (0.185, 0, r))
    bevel = hull(
        [
            (0.245, -0.01, r - 0.003),
            (0.245, 0.01, r - 0.003),
            (0.245, -0.01, r + 0.003),
            (0.245, 0.01, r + 0.003),
            (0.265, -0.01, r - 0.003),
            (0.265, 0.01, r - 0.003),
        ]
    )
    return union([handle, ferrule, shank, bevel])


def crowbar() -> trimesh.Trimesh:
    r = 0.011
    shaft = [(0.0, 0.0, r), (0.30, 0.0, r)]
    hook = arc((0.30, 0.035, r), 0.035, -np.pi / 2, np.pi / 2 + 0.5, 10)  # the curved, hooked end
    claw_tip = hook[-1] + np.array([-0.012, -0.006, 0.0])
    pts = np.vstack([shaft, hook[1:], [claw_tip]])
    bent_end = [(0.0, 0.0, r), (-0.03, 0.012, r)]  # the slightly bent, flattened pry end
    blade = hull(
        [
            (-0.03, 0.004, r - 0.005),
            (-0.03, 0.02, r - 0.005),
            (-0.03, 0.004, r + 0.005),
            (-0.03, 0.02, r + 0.005),
            (-0.052, 0.014, r - 0.002),
            (-0.052, 0.022, r - 0.002),
            (-0.052, 0.014, r + 0.002),
            (-0.052, 0.022, r + 0.002),
        ]
    )
    return union(tube(pts, r) + tube(bent_end, r) + [blade])


def shovel() -> trimesh.Trimesh:
    r, z = 0.014, 0.03
    grip = cylinder((-0.01, -0.05, z), (-0.01, 0.05, z), 0.014, 10)  # T-grip
    shaft = cylinder((-0.01, 0, z), (0.22, 0, z), r, 10)
    socket = frustum((0.2, 0, z), r, (0.25, 0, 0.02), 0.022, 12)
    x0, x1 = 0.24, 0.36
    bottom = prism([(x0, -0.06), (x1, -0.06), (x1 + 0.03, 0.0), (x1, 0.06), (x0, 0.06)], 0.0, 0.004)  # pointed blade
    sides = [  # raised side walls make the blade a scoop
        hull(
            [
                (x0, s * 0.056, 0.0),
                (x1, s * 0.056, 0.0),
                (x0, s * 0.068, 0.03),
                (x1 - 0.03, s * 0.068, 0.022),
                (x0, s * 0.064, 0.0),
                (x1, s * 0.064, 0.0),
                (x0, s * 0.062, 0.03),
            ]
        )
        for s in (-1, 1)
    ]
    return union([grip, shaft, socket, bottom, *sides])


def hacksaw() -> trimesh.Trimesh:
    t, z = 0.008, 0.008
    top = box((0.30, 0.012, 2 * t), (0.15, 0.085, z))
    front = box((0.012, 0.09, 2 * t), (0.30, 0.045, z))
    back = box((0.012, 0.09, 2 * t), (0.0, 0.045, z))
    blade = box((0.30, 0.012, 0.003), (0.15, 0.006, z))
    teeth = [
        hull(
            [
                (x, 0.0, z - 0.0015),
                (x + 0.006, 0.0, z - 0.0015),
                (x + 0.003, -0.004, z - 0.0015),
                (x, 0.0, z + 0.0015),
                (x + 0.006, 0.0, z + 0.0015),
                (x + 0.003, -0.004, z + 0.0015),
            ]
        )
        for x in np.arange(0.01, 0.29, 0.012)
    ]
    grip = prism([(-0.005, 0.09), (-0.045, 0.085), (-0.075, 0.03), (-0.05, 0.02), (-0.005, 0.05)], 0.0, 0.016)
    return union([top, front, back, blade, *teeth, grip])


def paintroller() -> trimesh.Trimesh:
    rr = 0.024  # roller radius: the roller lies on the table, the handle is lifted by the frame
    handle = frustum((0.0, 0.0, rr), 0.013, (0.12, 0.0, rr), 0.016, 10)
    frame = tube([(0.12, 0.0, rr), (0.17, 0.0, rr), (0.2, -0.03, rr), (0.22, -0.03, rr)], 0.0035)
    axle = cylinder((0.22, -0.03, rr), (0.22, 0.16, rr), 0.004, 8)
    roller = cylinder((0.22, -0.02, rr), (0.22, 0.16, rr), rr, 24)
    return union([handle, *frame, axle, roller])


def tweezer() -> trimesh.Trimesh:
    parts = [box((0.012, 0.012, 0.004), (0.0, 0.0, 0.002))]
    for s in (-1, 1):
        parts.append(
            hull(
                [
                    (0.0, s * 0.001, 0),
                    (0.0, s * 0.006, 0),
                    (0.0, s * 0.001, 0.004),
                    (0.0, s * 0.006, 0.004),
                    (0.115, s * 0.0025, 0),
                    (0.115, s * 0.004, 0),
                    (0.115, s * 0.0025, 0.003),
                    (0.115, s * 0.004, 0.003),
                ]
            )
        )
        # the two arms meet at a point: pointed jaws with a slight outward grip bulge mid-way
        parts.append(
            hull(
                [
                    (0.04, s * 0.004, 0),
                    (0.07, s * 0.004, 0),
                    (0.055, s * 0.008, 0),
                    (0.04, s * 0.004, 0.004),
                    (0.07, s * 0.004, 0.004),
                    (0.055, s * 0.008, 0.004),
                ]
            )
        )
    return union(parts)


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


def needlenose() -> trimesh.Trimesh:
    return union(_plier_body(nose=0.065, nose_width=0.014, open_angle=0.0))


def plier() -> trimesh.Trimesh:
    parts = _plier_body(nose=0.045, nose_width=0.022, open_angle=0.0)
    parts += [box((0.003, 0.02, 0.013), (0.015 + 0.008 * i, 0.0, 0.006)) for i in range(3)]  # jaw teeth
    return union(parts)


def gooseneck() -> trimesh.Trimesh:
    return union(_plier_body(nose=0.075, nose_width=0.016, open_angle=0.0, neck_bend=0.45))


def plier_open() -> trimesh.Trimesh:
    return union(_plier_body(nose=0.045, nose_width=0.022, open_angle=0.55))


def mallet() -> trimesh.Trimesh:
    rh = 0.035
    handle = _handle(0.26, 0.013, 0.0, z=rh)
    head = cylinder((0.27, -0.065, rh), (0.27, 0.065, rh), rh, 24)
    return union([handle, head])


def hammer() -> trimesh.Trimesh:
    z = 0.016
    handle = frustum((0.0, 0.0, z), 0.013, (0.27, 0.0, z), 0.011, 8)
    grip_end = sphere((0.0, 0.0, z), 0.014, (1.0, 1.0, 1.0))
    eye = box((0.03, 0.04, 2 * z), (0.28, 0.0, z))  # the heavy steel head
    face = cylinder((0.28, 0.015, z), (0.28, 0.06, z), 0.015, 20)
    neck = frustum((0.28, -0.015, z), 0.013, (0.28, -0.03, z), 0.01, 16)
    claw = []
    for s in (-1, 1):  # split, curved claw
        pts = arc((0.24, -0.03, z + s * 0.006), 0.04, 0.0, -0.9, 5, z + s * 0.006)
        claw += tube(pts, [0.007, 0.006, 0.005, 0.004, 0.003], 10)
    return union([handle, grip_end, eye, face, neck, *claw])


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
    bowl = _bowl((0.157, 0.0, depth), 0.03, 0.021, depth, 0.0025)
    return union([handle, bowl])


def knife() -> trimesh.Trimesh:
    handle = box((0.10, 0.02, 0.014), (0.05, 0.0, 0.007))
    bolster = box((0.01, 0.024, 0.016), (0.105, 0.0, 0.008))
    blade = prism([(0.105, -0.012), (0.19, -0.012), (0.225, 0.0), (0.23, 0.008), (0.105, 0.01)], 0.0055, 0.0085)
    return union([handle, bolster, blade])


def spatula() -> trimesh.Trimesh:
    handle = _handle(0.15, 0.011, 0.0, z=0.022)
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


def wrench() -> trimesh.Trimesh:
    t = 0.006
    bar = box((0.14, 0.016, t), (0.0, 0.0, t / 2))
    open_end = difference(
        cylinder((0.085, 0.0, 0.0), (0.085, 0.0, t), 0.022, 24),
        [box((0.04, 0.015, 0.02), (0.105, 0.0, t / 2), yaw=0.26)],
    )
    box_end = difference(
        cylinder((-0.085, 0.0, 0.0), (-0.085, 0.0, t * 1.4), 0.02, 24),
        [cylinder((-0.085, 0.0, -0.01), (-0.085, 0.0, 0.02), 0.011, 12)],
    )
    return union([bar, open_end, box_end])


def screwdriver() -> trimesh.Trimesh:
    r = 0.015
    handle = cylinder((0.0, 0.0, r), (0.1, 0.0, r), r, 6)  # hexagonal so that it does not roll away
    cap = sphere((0.0, 0.0, r), r * 0.9, (0.5, 1.0, 1.0))
    collar = frustum((0.1, 0.0, r), r * 0.85, (0.115, 0.0, r), 0.005, 12)
    shaft = cylinder((0.11, 0.0, r), (0.21, 0.0, r), 0.003, 10)
    tip = hull(
        [
            (0.21, -0.003, r - 0.003),
            (0.21, 0.003, r - 0.003),
            (0.21, -0.003, r + 0.003),
            (0.21, 0.003, r + 0.003),
            (0.222, -0.003, r - 0.0008),
            (0.222, 0.003, r - 0.0008),
            (0.222, -0.003, r + 0.0008),
            (0.222, 0.003, r + 0.0008),
        ]
    )
    return union([handle, cap, collar, shaft, tip])


def clamp() -> trimesh.Trimesh:
    t, z = 0.012, 0.006
    frame = [
        box((0.11, 0.016, t), (0.055, 0.07, z)),
        box((0.016, 0.086, t), (0.0, 0.035, z)),
        box((0.05, 0.016, t), (0.025, 0.0, z)),
    ]
    screw = cylinder((0.09, 0.085, z), (0.09, -0.03, z), 0.005, 10)
    pad = cylinder((0.09, -0.0, z), (0.09, 0.008, z), 0.012, 14)
    tbar = cylinder((0.06, -0.03, z), (0.12, -0.03, z), 0.004, 8)
    return union([*frame, screw, pad, tbar])


def wok() -> trimesh.Trimesh:
    depth = 0.055
    bowl = _bowl((0.0, 0.0, depth), 0.11, 0.11, depth, 0.004)
    foot = cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 0.006), 0.04, 20)  # flat bottom it rests on
    handle = frustum((0.1, 0.0, depth - 0.005), 0.011, (0.27, 0.0, depth + 0.03), 0.014, 8)
    return union([bowl, foot, handle])


def pickaxe() -> trimesh.Trimesh:
    r = 0.015
    handle = frustum((0.0, 0.0, r), 0.013, (0.33, 0.0, r), 0.016, 8)
    ys = np.linspace(0.1, -0.1, 11)
    head = np.stack([0.335 - 0.9 * ys**2, ys, np.full_like(ys, r)], 1)  # pick curving back at both tips
    radii = np.minimum(0.004 + 0.012 * np.sin(np.linspace(0.0, np.pi, 11)), r)
    return union([handle, *tube(head, radii, 10)])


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


def trowel() -> trimesh.Trimesh:
    zh = 0.035
    handle = frustum((0.0, 0.0, zh), 0.013, (0.11, 0.0, zh), 0.016, 8)
    ferrule = cylinder((0.105, 0.0, zh), (0.12, 0.0, zh), 0.012, 12)
    neck = tube([(0.115, 0.0, zh), (0.14, 0.0, zh), (0.15, 0.0, 0.006)], 0.005)  # offset tang lifts the handle
    halves = [
        hull(
            [
                (0.14, 0.0, 0.002),
                (0.28, 0.0, 0.002),
                (0.15, s * 0.04, 0.008),
                (0.2, s * 0.036, 0.008),
                (0.14, 0.0, 0.0052),
                (0.28, 0.0, 0.0052),
                (0.15, s * 0.04, 0.0112),
                (0.2, s * 0.036, 0.0112),
            ]
        )
        for s in (-1, 1)
    ]
    return union([handle, ferrule, *neck, *halves])


def ladle() -> trimesh.Trimesh:
    depth = 0.03
    bowl = _bowl((0.0, 0.0, depth), 0.042, 0.042, depth, 0.0025)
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


def gavel() -> trimesh.Trimesh:
    rh = 0.026
    handle = frustum((0.0, 0.0, rh), 0.009, (0.2, 0.0, rh), 0.011, 10)
    knob = sphere((0.0, 0.0, rh), 0.013)
    head = cylinder((0.21, -0.045, rh), (0.21, 0.045, rh), rh, 24)
    bands = [cylinder((0.21, y - 0.003, rh), (0.21, y + 0.003, rh), rh + 0.002, 24) for y in (-0.03, 0.03)]
    return union([handle, knob, head, *bands])


def squeegee() -> trimesh.Trimesh:
    zh = 0.016
    handle = frustum((0.0, 0.0, zh), 0.012, (0.14, 0.0, zh), 0.014, 8)
    holder = box((0.02, 0.25, 0.022), (0.15, 0.0, 0.017))
    rubber = box((0.008, 0.25, 0.01), (0.164, 0.0, 0.005))  # flat, blunt rubber edge
    return union([handle, holder, rubber])


def powerdrill() -> trimesh.Trimesh:
    t = 0.055  # lies on its side: the pistol profile is in the xy plane
    body = prism([(0.0, 0.0), (0.17, 0.0), (0.17, 0.06), (0.0, 0.06)], 0.0, t)
    grip = prism([(0.03, 0.0), (0.075, 0.0), (0.06, -0.1), (0.015, -0.1)], 0.006, t - 0.006)
    battery = box((0.09, 0.03, t + 0.006), (0.04, -0.11, t / 2))
    chuck = cylinder((0.17, 0.03, t / 2), (0.21, 0.03, t / 2), 0.017, 16)
    bit = cylinder((0.21, 0.03, t / 2), (0.26, 0.03, t / 2), 0.003, 8)
    return union([body, grip, battery, chuck, bit])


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


def horseshoe() -> trimesh.Trimesh:
    pts = arc((0.0, 0.0, 0.005), 0.055, -np.pi * 0.62, np.pi * 0.62, 15)
    branch = [sphere(p, 1.0, (0.011, 0.011, 0.005)) for p in pts]  # flat bar: ellipsoid beads fused along the U
    links = [
        hull(
            np.vstack([sphere(a, 1.0, (0.011, 0.011, 0.005)).vertices, sphere(b, 1.0, (0.011, 0.011, 0.005)).vertices])
        )
        for a, b in zip(pts[:-1], pts[1:])
    ]
    calkins = [box((0.012, 0.016, 0.012), (p[0], p[1], 0.006)) for p in (pts[0], pts[-1])]
    return union([*branch, *links, *calkins])


SPECS: dict[str, ToolSpec] = {
    spec.name: spec
    for spec in [
        ToolSpec("axe", axe, 0.75, "hatchet, 0.39 m"),
        ToolSpec("chisel", chisel, 0.2, "25 mm wood chisel"),
        ToolSpec("crowbar", crowbar, 0.9, "0.41 m pry bar with a hooked end"),
        ToolSpec("shovel", shovel, 0.9, "camping shovel with T-grip"),
        ToolSpec("hacksaw", hacksaw, 0.5, "junior-to-full hacksaw frame, 0.3 m blade"),
        ToolSpec("paintroller", paintroller, 0.3, "0.18 m paint roller on a cage frame"),
        ToolSpec("tweezer", tweezer, 0.02, "12 cm pointed tweezer"),
        ToolSpec("whisk", whisk, 0.1, "balloon whisk, 0.27 m"),
        ToolSpec("needlenose", needlenose, 0.15, "needle-nose plier, 0.18 m"),
        ToolSpec("plier", plier, 0.25, "combination plier, 0.16 m"),
        ToolSpec("gooseneck", gooseneck, 0.18, "bent-nose (gooseneck) plier"),
        ToolSpec("plier-open", plier_open, 0.25, "combination plier with open jaws"),
        ToolSpec("mallet", mallet, 0.6, "rubber mallet, 0.3 m"),
        ToolSpec("hammer", hammer, 0.6, "claw hammer, 0.3 m"),
        ToolSpec("banana", banana, 0.15, "ripe banana, 0.19 m chord"),
        ToolSpec("fork", fork, 0.05, "dinner fork, 0.21 m"),
        ToolSpec("spoon", spoon, 0.04, "dessert spoon, 0.19 m"),
        ToolSpec("knife", knife, 0.12, "kitchen utility knife, 0.23 m"),
        ToolSpec("spatula", spatula, 0.1, "turner spatula, 0.3 m"),
        ToolSpec("scissors", scissors, 0.1, "office scissors, 0.19 m"),
        ToolSpec("wrench", wrench, 0.15, "13 mm combination wrench"),
        ToolSpec("screwdriver", screwdriver, 0.1, "flat-blade screwdriver, 0.22 m"),
        ToolSpec("clamp", clamp, 0.35, "small C-clamp"),
        ToolSpec("wok", wok, 0.9, "22 cm wok with a stick handle"),
        ToolSpec("pickaxe", pickaxe, 1.0, "hand pick, 0.36 m handle"),
        ToolSpec("faucet", faucet, 0.6, "kitchen faucet with a gooseneck spout, detached"),
        ToolSpec("dustpan", dustpan, 0.25, "hand dustpan with a short handle"),
        ToolSpec("trowel", trowel, 0.2, "garden trowel, 0.28 m"),
        ToolSpec("ladle", ladle, 0.15, "soup ladle, 0.3 m"),
        ToolSpec("tongs", tongs, 0.12, "kitchen tongs, 0.25 m"),
        ToolSpec("gavel", gavel, 0.25, "judge's gavel"),
        ToolSpec("squeegee", squeegee, 0.2, "25 cm window squeegee"),
        ToolSpec("powerdrill", powerdrill, 1.4, "cordless drill with battery"),
        ToolSpec("wineglass", wineglass, 0.15, "red-wine glass, 0.18 m tall"),
        ToolSpec("shoehorn", shoehorn, 0.04, "19 cm shoehorn"),
        ToolSpec("horseshoe", horseshoe, 0.45, "steel horseshoe, 0.13 m"),
    ]
}


def build_mesh(name: str) -> trimesh.Trimesh:
    """The watertight visual mesh of a library tool, resting on z = 0."""
    if name not in SPECS:
        raise KeyError(f"no procedural model for tool {name!r}; known: {', '.join(sorted(SPECS))}")
    mesh = SPECS[name].build()
    if not mesh.is_watertight or mesh.volume <= 0 or mesh.body_count != 1:
        raise RuntimeError(f"procedural model of {name!r} is not one closed solid; fix its parts in procedural.py")
    return mesh
