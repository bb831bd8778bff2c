"""Regenerate the built-in tool library under ``assets/tools/`` from the procedural models.

The output is committed; regenerating gives byte-identical files (fixed coacd seed, fixed
number formatting), which ``tests/test_tools.py`` checks on a few tools.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from tqdm import tqdm

from atla_ms.errors import ToolError
from atla_ms.tools.library import Tool, builtin_tools_dir
from atla_ms.tools.procedural import SPECS, build_mesh
from atla_ms.tools.tooldir import write_tool


def generate_tool(name: str, root: Path | None = None) -> Tool:
    spec = SPECS[name]
    return write_tool(
        build_mesh(name),
        name=name,
        split=spec.split,
        mass=spec.mass,
        source="procedural",
        root=root or builtin_tools_dir(),
        overwrite=True,
        extra_meta={"specimen": spec.note},
    )


def generate_library(names: Iterable[str] | None = None, root: Path | None = None) -> list[Tool]:
    selected = list(names or SPECS)
    unknown = [n for n in selected if n not in SPECS]
    if unknown:
        raise ToolError(f"no procedural model for {', '.join(unknown)}: choose from {', '.join(SPECS)}")
    return [generate_tool(name, root) for name in tqdm(selected, desc="tools", unit="tool")]
