"""Where user data lives: an environment variable wins, else the platform's user folder."""

from __future__ import annotations

import os
from pathlib import Path


def user_path(env_var: str, kind: str, leaf: str) -> Path:
    """``$env_var`` if set, else ``<user data or cache dir>/atla-ms/<leaf>`` (kind: data|cache)."""
    value = os.environ.get(env_var)
    if value:
        return Path(value).expanduser()
    import platformdirs

    base = platformdirs.user_cache_dir("atla-ms") if kind == "cache" else platformdirs.user_data_dir("atla-ms")
    return Path(base) / leaf
