"""The ``atla-ms`` command: one subcommand group per part of the project.

Heavy imports (SAPIEN, torch, Ray) happen inside the handlers so that ``atla-ms --help`` and
bad-input errors answer quickly. Expected errors (bad input) print one ``error:`` line and
exit with status 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


class UserError(Exception):
    """Raised by handlers for bad input: printed as one line, exit status 2."""


# --- tools ------------------------------------------------------------------------------------


def _tools_list(args) -> int:
    from atla_ms.tools import list_tools

    tools = list_tools(args.split, tools_dir=args.tools_dir)
    print(f"{'name':<13}{'split':<7}{'source':<12}{'size x*y*z (cm)':<22}{'mass kg':>8}{'parts':>7}")
    for t in tools:
        dims = "x".join(f"{d * 100:.1f}" for d in t.dimensions)
        print(f"{t.name:<13}{t.split:<7}{t.source:<12}{dims:<22}{t.mass:>8.3g}{t.num_convex_parts:>7}")
    counts = {s: sum(t.split == s for t in tools) for s in ("train", "test")}
    print(f"{len(tools)} tools ({counts['train']} train, {counts['test']} test)")
    return 0


def _tools_show(args) -> int:
    from atla_ms.tools import get_tool
    from atla_ms.tools.preview import render_preview

    tool = get_tool(args.name, tools_dir=args.tools_dir)
    out = render_preview(tool, Path(args.out or f"{tool.name}.png"))
    print(f"{tool.name}: {tool.split}, {tool.source}, {tool.num_convex_parts} convex parts, {tool.mass:g} kg, in {tool.directory}")
    print(f"wrote {out}")
    return 0


def _tools_import(args) -> int:
    from atla_ms.tools.importer import import_mesh

    tool = import_mesh(args.path, args.name, scale=args.scale, mass=args.mass, split=args.split, tools_dir=args.tools_dir, keep_orientation=args.keep_orientation)
    dims = " x ".join(f"{d * 100:.1f}" for d in tool.dimensions)
    print(f"imported {tool.name} ({dims} cm, {tool.num_convex_parts} convex parts, {tool.mass:g} kg) into {tool.directory}")
    return 0


def _tools_generate(args) -> int:
    from atla_ms.tools.generate import generate_library

    tools = generate_library(args.names or None)
    print(f"wrote {len(tools)} tools under {tools[0].directory.parent if tools else '-'}")
    return 0


# --- tasks ------------------------------------------------------------------------------------


def _tasks_list(args) -> int:
    from atla_ms.tasks import TASKS

    print(f"{'task':<8}{'environment':<16}{'action':<22}{'horizon':>8}  {'tool kg':>7}  views")
    for name, (env_id, spec) in TASKS.items():
        action = f"{len(spec.axes)}-D ({','.join(spec.axes)})"
        print(f"{name:<8}{env_id:<16}{action:<22}{spec.horizon:>8}  {spec.tool_mass:>7g}  {' + '.join(spec.views)}")
    return 0


def _print_episode(result) -> None:
    print(
        f"{result.task} with {result.tool} ({result.policy} policy): return {result.episode_return:.3f} over {result.steps} steps, "
        f"normalised return {result.normalized_return:.3f}, final normalised reward {result.final_normalized_reward:.3f}, success {result.success}"
    )
    for label, path in (("video", result.video), ("image", result.image)):
        if path is not None:
            print(f"{label}: {path}")


def _tasks_demo(args) -> int:
    from atla_ms.tasks.demo import run_episode

    image = args.image or (args.video.with_suffix(".png") if args.video else None)
    _print_episode(run_episode(args.task, args.tool, policy=args.policy, seed=args.seed, video=args.video, image=image))
    return 0


def _quickstart(args) -> int:
    from atla_ms.tasks.demo import run_episode

    out = Path(args.run_dir)
    print(f"quickstart: one scripted pushing episode with the {args.tool} (a test tool), recorded under {out}/")
    _print_episode(run_episode("push", args.tool, policy="scripted", seed=args.seed, video=out / f"push_{args.tool}.mp4", image=out / f"push_{args.tool}.png"))
    return 0


def _doctor(args) -> int:
    from atla_ms import doctor

    return doctor.main(quiet=args.quiet)


# --- parser -----------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="atla-ms", description="Language-conditioned meta-learning of robot tool manipulation (ATLA) on ManiSkill3 and Ray.")
    groups = parser.add_subparsers(dest="group", required=True, metavar="COMMAND")

    tools = groups.add_parser("tools", help="the tool library: list, preview, import meshes")
    tool_cmds = tools.add_subparsers(dest="command", required=True, metavar="ACTION")
    tools_dir_help = "user tool directory (default: $ATLA_MS_TOOLS_DIR or the user data dir)"

    p = tool_cmds.add_parser("list", help="list tools with split, size, mass and convex part count")
    p.add_argument("--split", choices=("train", "test"), help="only tools of this split")
    p.add_argument("--tools-dir", type=Path, help=tools_dir_help)
    p.set_defaults(handler=_tools_list)

    p = tool_cmds.add_parser("show", help="write a PNG preview of a tool and its convex parts")
    p.add_argument("name")
    p.add_argument("--out", help="PNG path (default: NAME.png)")
    p.add_argument("--tools-dir", type=Path, help=tools_dir_help)
    p.set_defaults(handler=_tools_show)

    p = tool_cmds.add_parser("import", help="turn a mesh file (OBJ, STL, PLY, GLB, ...) into a tool")
    p.add_argument("path", type=Path)
    p.add_argument("--name", required=True, help="tool name: lower-case letters, digits, '-', '_'")
    p.add_argument("--scale", type=float, default=1.0, help="metres per file unit (0.001 for a file in mm)")
    p.add_argument("--mass", type=float, default=0.3, help="real-world mass in kg (tasks may override)")
    p.add_argument("--split", choices=("train", "test"), default="train")
    p.add_argument("--keep-orientation", action="store_true", help="use the file's orientation (z up) instead of its most stable resting pose")
    p.add_argument("--tools-dir", type=Path, help=tools_dir_help)
    p.set_defaults(handler=_tools_import)

    p = tool_cmds.add_parser("generate", help="regenerate the built-in library under assets/tools (developers)")
    p.add_argument("names", nargs="*", help="only these tools")
    p.set_defaults(handler=_tools_generate)

    tasks = groups.add_parser("tasks", help="the four ManiSkill tool tasks: list, demo episodes")
    task_cmds = tasks.add_subparsers(dest="command", required=True, metavar="ACTION")
    p = task_cmds.add_parser("list", help="the tasks with their action dims, horizons and views")
    p.set_defaults(handler=_tasks_list)
    p = task_cmds.add_parser("demo", help="record one episode with a scripted or random policy")
    p.add_argument("--task", required=True, choices=("push", "lift", "sweep", "hammer"))
    p.add_argument("--tool", required=True)
    p.add_argument("--policy", choices=("scripted", "random"), default="scripted")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--video", type=Path, help="write an MP4 of the episode here")
    p.add_argument("--image", type=Path, help="write the last frame as PNG here (default: beside the video)")
    p.set_defaults(handler=_tasks_demo)

    p = groups.add_parser("quickstart", help="the main job on embedded defaults (see README)")
    p.add_argument("--run-dir", default="runs/quickstart")
    p.add_argument("--tool", default="hammer")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(handler=_quickstart)

    p = groups.add_parser("doctor", help="print versions and check that SAPIEN can render here")
    p.add_argument("--quiet", action="store_true", help="print one line unless something is wrong")
    p.set_defaults(handler=_doctor)

    return parser


def main(argv: list[str] | None = None) -> int:
    from atla_ms.tools.library import ToolError

    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except (UserError, ToolError, FileExistsError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
