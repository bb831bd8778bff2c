"""Low-poly render meshes for the Panda: what makes rgb observations affordable on a CPU.

On lavapipe (Vulkan on the CPU) a camera capture costs about 44 ms with ManiSkill's Panda, of
which about 85% is rasterising its detailed visual meshes (135k triangles; its collision
meshes have 2.3k). The observation cameras see the robot at 128x128, where a tenth of the
triangles draws the same picture (docs/tasks.md gives the pixel differences; a test checks
them). This module builds, once per machine, a copy of the Panda's URDF whose visual meshes
are decimated, and caches it; the collision meshes, inertias and joints are the original
files, so the physics is unchanged. Videos and previews keep the full meshes.

Decimation is quadric (trimesh's ``fast-simplification`` backend) on each material's part
with its vertices merged first (the shipped meshes store three vertices per triangle, which
decimation would tear apart), then unmerged again so that shading stays flat like the
original's. The hand keeps 30% and the fingers all of their triangles: the wrist camera of
the lifting task sees them from a few centimetres.
"""

from __future__ import annotations

import functools
import hashlib
import json
import re
from pathlib import Path

from atla_ms.atomic import atomic_dir
from atla_ms.paths import user_path

#: Fraction of each visual mesh's triangles kept; links not named keep ``LINK_FRACTION``.
LINK_FRACTION = 0.1
KEPT_FRACTION = {"hand": 0.3, "finger": 1.0}
#: Parts this small are left alone (decimating them saves nothing and can empty them).
MIN_TRIANGLES = 12
#: Bumped when the way the meshes are made changes, so that old caches are not reused.
RECIPE_VERSION = 1


def default_cache_dir() -> Path:
    return user_path("ATLA_MS_CACHE_DIR", "cache", "") / "robot_meshes"


def full_panda_urdf() -> Path:
    """ManiSkill's Panda description (the one :class:`~atla_ms.tasks.agent.ToolPanda` loads)."""
    from mani_skill.agents.robots.panda.panda import Panda

    return Path(Panda.urdf_path)


def _visual_meshes(urdf_text: str) -> list[str]:
    """The visual mesh paths a URDF names, relative to its folder, in order of first use."""
    blocks = re.findall(r"<visual>(.*?)</visual>", urdf_text, flags=re.S)
    visuals = [m for block in blocks for m in re.findall(r'<mesh filename="([^"]+)"', block)]
    return list(dict.fromkeys(visuals))


def _cache_key(source: Path) -> str:
    """Changes with the recipe and with the source files: a ManiSkill upgrade or another
    environment (the URDF names the source's collision meshes by absolute path) rebuilds."""
    text = source.read_text()
    recipe = json.dumps([RECIPE_VERSION, LINK_FRACTION, KEPT_FRACTION, MIN_TRIANGLES], sort_keys=True)
    srdf = source.with_suffix(".srdf")
    parts = [recipe, str(source.resolve()), text, srdf.read_text() if srdf.exists() else ""]
    parts += [f"{m}:{(source.parent / m).stat().st_size}" for m in _visual_meshes(text)]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def decimate_glb(source: Path, target: Path, fraction: float) -> tuple[int, int]:
    """Writes ``source`` (a glb scene) to ``target`` with each part keeping ``fraction`` of its
    triangles and its material; returns the triangle counts before and after."""
    import trimesh

    scene = trimesh.load(source, force="scene")
    before = after = 0
    for name, part in list(scene.geometry.items()):
        keep = max(MIN_TRIANGLES, int(len(part.faces) * fraction))
        before += len(part.faces)
        if len(part.faces) > keep:
            merged = part.copy()
            merged.merge_vertices(merge_norm=True, merge_tex=True)
            low = merged.simplify_quadric_decimation(face_count=keep)
            low.unmerge_vertices()
            low.visual = trimesh.visual.TextureVisuals(material=part.visual.material)
            scene.geometry[name] = low
        after += len(scene.geometry[name].faces)
    scene.export(target)
    return before, after


@functools.cache
def low_poly_panda_urdf(cache_dir: Path | None = None) -> Path:
    """The cached low-poly Panda URDF, built on first use (about 3 s) and atomically, so that
    concurrent rollout workers and interrupted builds never see a partial copy. Remembered
    per process: an env reads it at every reconfigure."""
    source = full_panda_urdf()
    folder = (cache_dir or default_cache_dir()) / f"panda_v2-{_cache_key(source)}"
    urdf = folder / source.name
    if urdf.exists():
        return urdf
    text = source.read_text()
    visuals = _visual_meshes(text)
    counts = {}
    with atomic_dir(folder, keep_existing=True) as staging:
        for mesh in visuals:
            name = Path(mesh).stem
            fraction = KEPT_FRACTION.get(name, LINK_FRACTION)
            counts[mesh] = decimate_glb(source.parent / mesh, staging / Path(mesh).name, fraction)

        # Visual meshes point into the cache, everything else back at ManiSkill's own files.
        def relink(match: re.Match) -> str:
            path = match.group(1)
            return f'filename="{Path(path).name if path in counts else source.parent / path}"'

        (staging / source.name).write_text(re.sub(r'filename="([^"]+)"', relink, text))
        srdf = source.with_suffix(".srdf")
        if srdf.exists():  # the loader looks for the SRDF (collision-ignore pairs) beside the URDF
            (staging / srdf.name).write_text(srdf.read_text())
        (staging / "triangles.json").write_text(json.dumps(counts, indent=1))
    return urdf


def triangle_counts(cache_dir: Path | None = None) -> dict[str, tuple[int, int]]:
    """Per visual mesh: triangles in ManiSkill's Panda and in the low-poly copy."""
    urdf = low_poly_panda_urdf(cache_dir)
    return {k: tuple(v) for k, v in json.loads((urdf.parent / "triangles.json").read_text()).items()}
