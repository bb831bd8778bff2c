"""The tasks' cameras: the paper's 128x128 views (overhead, wrist, side) placed as in the
authors' original environments, and the 512x512 camera of videos."""

from __future__ import annotations

import math

from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils

from atla_ms.tasks.spec import TaskSpec, world

IMAGE_SIZE = 128
"""Side of the square RGB observations, as in the paper (its conv stack's input)."""


def camera_config(name: str, spec: TaskSpec, hand) -> CameraConfig:
    """One of a task's views; ``hand``: the link the wrist camera rides on."""
    if name == "overhead":
        pose = sapien_utils.look_at(eye=world(0.95, 0.0, 0.45), target=world(0.5, 0.0, 0.0))
        return CameraConfig("overhead", pose, IMAGE_SIZE, IMAGE_SIZE, fov=math.radians(65), near=0.01, far=10)
    if name == "wrist":
        pose = sapien_utils.look_at(eye=[0.05, 0.0, 0.0], target=[0.0, 0.0, 0.2])
        return CameraConfig(
            "wrist",
            pose,
            IMAGE_SIZE,
            IMAGE_SIZE,
            fov=math.radians(80),
            near=0.01,
            far=10,
            mount=hand,
        )
    if name == "side":
        eye, target = spec.extra["side_view"]
        return CameraConfig(
            "side",
            sapien_utils.look_at(eye=world(*eye), target=world(*target)),
            IMAGE_SIZE,
            IMAGE_SIZE,
            fov=math.radians(65),
            near=0.01,
            far=10,
        )
    raise KeyError(name)


def render_camera() -> CameraConfig:
    pose = sapien_utils.look_at(world(1.1, 0.7, 0.6), world(0.45, -0.05, 0.05))
    return CameraConfig("render_camera", pose, 512, 512, fov=1.0, near=0.01, far=10)
