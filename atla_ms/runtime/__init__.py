"""Distributed runtime on Ray: rollout actors, the central learner actor, weight broadcast,
fault-tolerant collection, and the ``atla-ms train`` entry point."""

from atla_ms.runtime.ray_runtime import RayRuntime, RuntimeConfig, init_ray

__all__ = ["RayRuntime", "RuntimeConfig", "init_ray"]
