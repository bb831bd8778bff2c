"""``atla-ms tools``: the tool library (list, show, import, generate)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import tyro

from atla_ms.choices import Split
from atla_ms.cli import Command
from atla_ms.errors import UserError

ToolsDir = Annotated[
    Path | None, tyro.conf.arg(help="user tool directory (default: $ATLA_MS_TOOLS_DIR or the user data dir)")
]


@dataclass(frozen=True)
class ListTools:
    split: Split | None = None
    """Only tools of this split."""
    tools_dir: ToolsDir = None


def list_tools(o: ListTools) -> int:
    from atla_ms.tools import list_tools

    tools = list_tools(o.split, tools_dir=o.tools_dir)
    print(f"{'name':<13}{'split':<7}{'source':<12}{'size x*y*z (cm)':<22}{'mass kg':>8}{'parts':>7}")
    for t in tools:
        dims = "x".join(f"{d * 100:.1f}" for d in t.dimensions)
        print(f"{t.name:<13}{t.split:<7}{t.source:<12}{dims:<22}{t.mass:>8.3g}{t.num_convex_parts:>7}")
    counts = {s: sum(t.split == s for t in tools) for s in ("train", "test")}
    print(f"{len(tools)} tools ({counts['train']} train, {counts['test']} test)")
    return 0


@dataclass(frozen=True)
class ShowTool:
    name: tyro.conf.Positional[str]
    """The tool."""
    out: Path | None = None
    """PNG path (default: NAME.png)."""
    tools_dir: ToolsDir = None


def show_tool(o: ShowTool) -> int:
    from atla_ms.tools import get_tool
    from atla_ms.tools.preview import render_preview

    tool = get_tool(o.name, tools_dir=o.tools_dir)
    out = render_preview(tool, Path(o.out or f"{tool.name}.png"))
    print(
        f"{tool.name}: {tool.split}, {tool.source}, {tool.num_convex_parts} convex parts, {tool.mass:g} kg, "
        f"in {tool.directory}"
    )
    print(f"wrote {out}")
    return 0


@dataclass(frozen=True)
class ImportTool:
    path: tyro.conf.Positional[Path]
    """The mesh file (OBJ, STL, PLY, GLB, ...)."""
    name: str
    """Tool name: lower-case letters, digits, '-', '_'."""
    scale: float | None = None
    """Metres per file unit (0.001 for a file in mm; default 1)."""
    units: Literal["mm", "cm", "m", "in"] | None = None
    """The file's units (instead of --scale)."""
    dry_run: bool = False
    """Print what would be made and write a preview PNG, no tool."""
    preview: Path | None = None
    """Where --dry-run writes the preview (default: NAME-preview.png)."""
    mass: float = 0.3
    """Real-world mass in kg (tasks may override)."""
    split: Split = "train"
    keep_orientation: bool = False
    """Use the file's orientation (z up) instead of its most stable resting pose."""
    describe: Annotated[tuple[str, ...], tyro.conf.UseAppendAction] = ()
    """A description of the tool (repeatable)."""
    describe_file: Path | None = None
    """A text file with one description per line."""
    corpus_dir: Path | None = None
    """User corpus directory (default: $ATLA_MS_CORPUS_DIR or the user data dir)."""
    tools_dir: ToolsDir = None


def import_tool(o: ImportTool) -> int:
    from atla_ms.language.corpus import add_free_descriptions, user_corpus_dir
    from atla_ms.tools.importer import import_mesh

    texts = list(o.describe)
    if o.describe_file:
        try:
            texts += [line for line in o.describe_file.read_text().splitlines() if line.strip()]
        except OSError as exc:
            raise UserError(f"cannot read --describe-file {o.describe_file}: {exc.strerror}") from exc
    if (o.describe or o.describe_file) and not any(t.strip() for t in texts):
        raise UserError("a --describe text is empty: give a sentence or two about the tool's shape and use")
    plan = import_mesh(
        o.path,
        o.name,
        scale=o.scale,
        units=o.units,
        mass=o.mass,
        split=o.split,
        tools_dir=o.tools_dir,
        keep_orientation=o.keep_orientation,
        dry_run=o.dry_run,
        preview=o.preview,
    )
    tool = plan.tool
    dims = " x ".join(f"{d * 100:.1f}" for d in tool.dimensions)
    made = f"{dims} cm, {tool.num_convex_parts} convex parts, {tool.mass:g} kg"
    fused = f"; {plan.bodies} closed parts fused into one solid" if plan.bodies > 1 else ""
    if plan.dry_run:
        print(f"dry run: {tool.name} would be {made}{fused}; nothing written; preview: {plan.preview}")
        return 0
    print(f"imported {tool.name} ({made}{fused}) into {tool.directory}")
    if texts:
        path = add_free_descriptions(tool.name, texts, o.corpus_dir or user_corpus_dir())
        print(f"added {len(texts)} description(s) to {path}")
    else:
        print(f'note: {tool.name} has no descriptions yet; language-conditioned methods need some (--describe "TEXT")')
    return 0


@dataclass(frozen=True)
class GenerateTools:
    names: tyro.conf.Positional[tuple[str, ...]] = ()
    """Only these tools (default: all)."""


def generate_tools(o: GenerateTools) -> int:
    from atla_ms.tools.generate import generate_library

    tools = generate_library(list(o.names) or None)
    print(f"wrote {len(tools)} tools under {tools[0].directory.parent if tools else '-'}")
    return 0


COMMANDS = {
    "list": Command(ListTools, list_tools, "list tools with split, size, mass and convex part count"),
    "show": Command(ShowTool, show_tool, "write a PNG preview of a tool and its convex parts"),
    "import": Command(ImportTool, import_tool, "turn a mesh file (OBJ, STL, PLY, GLB, ...) into a tool"),
    "generate": Command(
        GenerateTools, generate_tools, "regenerate the built-in library under assets/tools (developers)"
    ),
}
