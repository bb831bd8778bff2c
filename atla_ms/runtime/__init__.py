"""Distributed runtime on Ray: rollout actors, the central learner actor, weight broadcast,
fault-tolerant collection, adaptation jobs."""

from atla_ms.runtime.ray_adaptation import RayAdaptation
from atla_ms.runtime.ray_runtime import RayRuntime, RuntimeConfig, init_ray, ray_session

__all__ = ["RayAdaptation", "RayRuntime", "RuntimeConfig", "init_ray", "ray_session"]
