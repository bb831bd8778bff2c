"""``atla-ms doctor``: versions of the stack and whether SAPIEN can render on this machine."""

from __future__ import annotations

import importlib.metadata
import os
import platform
import sys

RENDER_FIX = (
    "no Vulkan device: on a CPU-only Debian machine install Mesa lavapipe >= 24.3 "
    "(Debian 12: add bookworm-backports, then 'apt-get install -t bookworm-backports mesa-vulkan-drivers'; "
    "scripts/setup.sh does this)"
)


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def render_device() -> str:
    """Name of the Vulkan device SAPIEN renders with; raises RuntimeError if there is none."""
    import sapien

    try:
        system = sapien.render.RenderSystem()
    except RuntimeError as exc:
        raise RuntimeError(f"{RENDER_FIX} (SAPIEN said: {exc})") from exc
    device = system.device
    kind = "CPU" if device.is_cpu else ("CUDA" if device.is_cuda else "GPU")
    return f"{device.name} ({kind})"


def report() -> tuple[list[tuple[str, str]], bool]:
    rows = [("python", platform.python_version()), ("platform", platform.platform())]
    rows += [
        (dist, _version(dist)) for dist in ("torch", "mani-skill", "sapien", "ray", "transformers", "coacd", "trimesh")
    ]
    rows.append(("cpus", str(os.cpu_count())))
    try:
        rows.append(("vulkan device", render_device()))
        ok = True
    except RuntimeError as exc:
        rows.append(("vulkan device", f"NONE: {exc}"))
        ok = False
    return rows, ok


def main(quiet: bool = False) -> int:
    rows, ok = report()
    if not quiet or not ok:
        width = max(len(k) for k, _ in rows)
        for key, value in rows:
            print(f"{key:<{width}}  {value}")
    if not ok:
        print(f"error: rendering is unavailable. {RENDER_FIX}", file=sys.stderr)
        return 1
    if quiet:
        print("rendering ok: " + dict(rows)["vulkan device"])
    return 0
