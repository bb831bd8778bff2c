"""The tool catalog: where tools live on disk, what a tool directory holds, how to list them.

A tool directory holds three files:

- ``visual.obj``: the closed visual mesh, origin at its centre of mass, resting pose with the
  table at ``z = -rest_height``;
- ``collision.obj``: the convex collision parts, one OBJ object (``o part_NNN``) each;
- ``tool.json``: metadata (name, split, source, size, mass, density, part count).

Built-in tools live under ``assets/tools/`` in this repository; imported tools under the user
tool directory (``$ATLA_MS_TOOLS_DIR``, or the platform's user data dir). Both are used the
same way by every task.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from atla_ms.errors import ToolError
from atla_ms.paths import user_path

SPLITS = ("train", "test")
VISUAL_FILE = "visual.obj"
COLLISION_FILE = "collision.obj"
META_FILE = "tool.json"


def assets_dir() -> Path:
    """The repository's asset folder (``$ATLA_MS_ASSETS`` overrides it)."""
    env = os.environ.get("ATLA_MS_ASSETS")
    return Path(env) if env else Path(__file__).resolve().parents[2] / "assets"


def builtin_tools_dir() -> Path:
    return assets_dir() / "tools"


def user_tools_dir() -> Path:
    """Where ``atla-ms tools import`` puts tools: ``$ATLA_MS_TOOLS_DIR`` or the user data dir."""
    return user_path("ATLA_MS_TOOLS_DIR", "data", "tools")


@dataclass(frozen=True)
class Tool:
    """One tool of the catalog, as described by its ``tool.json``."""

    name: str
    split: str
    source: str
    """``procedural`` (built-in) or ``imported``."""
    dimensions: tuple[float, float, float]
    """Extents of the resting pose's bounding box in metres (x, y, z)."""
    mass: float
    """Real-world mass in kg; tasks may load the tool with another mass."""
    volume: float
    num_convex_parts: int
    rest_height: float
    """Height of the centre of mass above the table in the resting pose."""
    color: tuple[float, float, float, float]
    directory: Path

    @property
    def density(self) -> float:
        return self.mass / self.volume

    @property
    def visual_path(self) -> Path:
        return self.directory / VISUAL_FILE

    @property
    def collision_path(self) -> Path:
        return self.directory / COLLISION_FILE

    @cached_property
    def collision_parts(self) -> list[np.ndarray]:
        """Vertices of each convex part, read from ``collision.obj``."""
        return read_obj_objects(self.collision_path)

    @classmethod
    def from_directory(cls, directory: Path) -> Tool:
        meta_path = directory / META_FILE
        try:
            meta = json.loads(meta_path.read_text())
            return cls(
                name=meta["name"],
                split=meta["split"],
                source=meta["source"],
                dimensions=tuple(meta["dimensions"]),
                mass=float(meta["mass"]),
                volume=float(meta["volume"]),
                num_convex_parts=int(meta["num_convex_parts"]),
                rest_height=float(meta["rest_height"]),
                color=tuple(meta["color"]),
                directory=directory,
            )
        except (OSError, json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ToolError(f"tool directory {directory} is broken ({exc}); delete it or re-import the tool") from exc


def read_obj_objects(path: Path) -> list[np.ndarray]:
    """Vertex arrays of each ``o`` object of an OBJ file (the convex parts)."""
    parts: list[list[list[float]]] = []
    for line in path.read_text().splitlines():
        if line.startswith("o "):
            parts.append([])
        elif line.startswith("v "):
            if not parts:
                parts.append([])
            parts[-1].append([float(v) for v in line.split()[1:4]])
    return [np.asarray(p, dtype=np.float64) for p in parts if p]


def _scan(root: Path) -> dict[str, Tool]:
    if not root.is_dir():
        return {}
    tools = {}
    for child in sorted(root.iterdir()):
        if child.is_dir() and not child.name.startswith(".") and (child / META_FILE).is_file():
            tool = Tool.from_directory(child)
            tools[tool.name] = tool
    return tools


def catalog(tools_dir: Path | None = None) -> dict[str, Tool]:
    """All tools by name: the built-in library, then the user's imported tools."""
    tools = _scan(builtin_tools_dir())
    for name, tool in _scan(tools_dir or user_tools_dir()).items():
        tools.setdefault(name, tool)
    return tools


def list_tools(split: str | None = None, tools_dir: Path | None = None) -> list[Tool]:
    """Tools sorted by name, optionally of one split (``train`` or ``test``)."""
    if split is not None and split not in SPLITS:
        raise ToolError(f"unknown split {split!r}: use one of {', '.join(SPLITS)}")
    return [t for _, t in sorted(catalog(tools_dir).items()) if split is None or t.split == split]


def tool_names(split: str | None = None, tools_dir: Path | None = None) -> list[str]:
    return [t.name for t in list_tools(split, tools_dir)]


def builtin_tool_names(split: str | None = None) -> list[str]:
    """The built-in library's tools, sorted by name, optionally of one split: the tools every
    run's embedding table lays out first, whatever the user has imported since."""
    return [name for name, t in sorted(_scan(builtin_tools_dir()).items()) if split is None or t.split == split]


def get_tool(name: str, tools_dir: Path | None = None) -> Tool:
    """One tool by name; an unknown name is a :class:`ToolError` listing the known ones."""
    tools = catalog(tools_dir)
    if name not in tools:
        raise ToolError(
            f"unknown tool {name!r}: run 'atla-ms tools list' to see the {len(tools)} known tools, "
            "or import it with 'atla-ms tools import'"
        )
    return tools[name]
