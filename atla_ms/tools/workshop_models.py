"""Procedural models of the workshop tools of the library (see :mod:`atla_ms.tools.procedural`),
each a function returning its watertight mesh in a stable resting pose on z = 0."""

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
    prism,
    sphere,
    tube,
    union,
)


def plier_body(nose: float, nose_width: float, open_angle: float, neck_bend: float = 0.0) -> list:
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
    return union([grip(0.36, r, 0.0), head, edge, flare])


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


def needlenose() -> trimesh.Trimesh:
    return union(plier_body(nose=0.065, nose_width=0.014, open_angle=0.0))


def plier() -> trimesh.Trimesh:
    parts = plier_body(nose=0.045, nose_width=0.022, open_angle=0.0)
    parts += [box((0.003, 0.02, 0.013), (0.015 + 0.008 * i, 0.0, 0.006)) for i in range(3)]  # jaw teeth
    return union(parts)


def gooseneck() -> trimesh.Trimesh:
    return union(plier_body(nose=0.075, nose_width=0.016, open_angle=0.0, neck_bend=0.45))


def plier_open() -> trimesh.Trimesh:
    return union(plier_body(nose=0.045, nose_width=0.022, open_angle=0.55))


def mallet() -> trimesh.Trimesh:
    rh = 0.035
    handle = grip(0.26, 0.013, 0.0, z=rh)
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


def pickaxe() -> trimesh.Trimesh:
    r = 0.015
    handle = frustum((0.0, 0.0, r), 0.013, (0.33, 0.0, r), 0.016, 8)
    ys = np.linspace(0.1, -0.1, 11)
    head = np.stack([0.335 - 0.9 * ys**2, ys, np.full_like(ys, r)], 1)  # pick curving back at both tips
    radii = np.minimum(0.004 + 0.012 * np.sin(np.linspace(0.0, np.pi, 11)), r)
    return union([handle, *tube(head, radii, 10)])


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
