"""A PNG preview of a tool: its visual mesh and its convex collision parts, side by side."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from atla_ms.tools.library import Tool


def _draw(ax, meshes: list[trimesh.Trimesh], colors: list, title: str, bounds: np.ndarray) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    for mesh, color in zip(meshes, colors):
        ax.add_collection3d(
            Poly3DCollection(mesh.vertices[mesh.faces], facecolor=color, edgecolor=(0, 0, 0, 0.15), linewidths=0.2)
        )
    center, half = bounds.mean(0), (bounds[1] - bounds[0]).max() / 2
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), center):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=35, azim=-60)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)


def render_preview(tool: Tool, out: Path) -> Path:
    """Write ``out`` (PNG) showing the tool and its convex parts; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    visual = trimesh.load(str(tool.visual_path), force="mesh", process=False)
    parts = [trimesh.convex.convex_hull(v) for v in tool.collision_parts]
    cmap = plt.get_cmap("tab20")
    fig = plt.figure(figsize=(10, 5), dpi=110)
    _draw(
        fig.add_subplot(1, 2, 1, projection="3d"),
        [visual],
        [tool.color],
        f"{tool.name} ({tool.split}, {tool.source})",
        visual.bounds,
    )
    _draw(
        fig.add_subplot(1, 2, 2, projection="3d"),
        parts,
        [cmap(i % 20) for i in range(len(parts))],
        f"{len(parts)} convex parts",
        visual.bounds,
    )
    dims = " x ".join(f"{d * 100:.1f}" for d in tool.dimensions)
    fig.suptitle(f"{dims} cm, {tool.mass:g} kg")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)
    return out
