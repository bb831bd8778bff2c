"""Shared fixtures: one real local Ray instance for the runtime tests (no local_mode)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def ray_local():
    import ray

    ray.init(
        address="local", num_cpus=2, object_store_memory=200 * 1024 * 1024, include_dashboard=False, log_to_driver=False
    )
    yield ray
    ray.shutdown()
