"""The ``atla-ms`` command. Every command is a typed dataclass of options, each with its
docstring, parsed by tyro, and a handler (:class:`Command`); each command group is one module
of this package. The first words pick the command from :data:`ENTRIES` without importing any
group, so ``atla-ms --help`` and a mistyped command answer at once; the group's module loads only
for the command that runs (with its options' types, which for train, evaluate and
experiment bring torch and Ray in).

Expected errors (bad input) print one ``error:`` line and exit with status 2; anything else
is a bug and keeps its traceback.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from dataclasses import dataclass

from atla_ms.errors import UserFacingError


@dataclass(frozen=True)
class Command:
    options: type
    """The dataclass tyro parses the command's options into."""
    run: Callable[[object], int]
    """The handler: takes the parsed options, returns the exit status."""
    help: str
    description: str = ""
    """The longer text of ``--help`` (default: ``help``)."""


#: command -> (module of this package, command in its COMMANDS, or None for a group, help).
ENTRIES: dict[str, tuple[str, str | None, str]] = {
    "tools": ("tools", None, "the tool library: list, preview, import meshes, generate the built-in ones"),
    "tasks": ("tasks", None, "the four ManiSkill tool tasks: list, demo and scripted episodes, point clouds"),
    "language": (
        "language",
        None,
        "descriptions (generated, or asked of an endpoint), encoder, embedding cache, t-SNE",
    ),
    "train": ("train", "train", "meta-train (or train a baseline) on Ray or in-process"),
    "evaluate": ("evaluate", "evaluate", "adapt trained runs to the test tools: results.csv, tables, curves"),
    "experiment": ("evaluate", "experiment", "train and evaluate methods x seeds into one report (resumable)"),
    "quickstart": ("evaluate", "quickstart", "the main job: short ATLA meta-training on pushing + adaptation"),
    "report": ("report", None, "tables, questions and analyses from results files and runs"),
    "video": ("adapt", "video", "record an episode of a run's policy, before or after adaptation"),
    "adapt": ("adapt", "adapt", "your own tool: import a mesh, describe it, adapt a trained policy to it"),
    "doctor": ("doctor", "doctor", "print versions and check that SAPIEN can render here"),
}


def _usage(commands: dict[str, str], prog: str, what: str) -> str:
    width = max(map(len, commands)) + 2
    lines = [f"usage: {prog} {what} [OPTIONS]   ({prog} {what} --help for its options)", "", f"{what.lower()}s:"]
    lines += [f"  {name:<{width}}{text}" for name, text in commands.items()]
    return "\n".join(lines)


def _commands(module: str) -> dict[str, Command]:
    return importlib.import_module(f"atla_ms.cli.{module}").COMMANDS


def resolve(argv: list[str]) -> tuple[str, Command, list[str]]:
    """(program name, command, its own arguments) of a command line; a usage text for what is
    missing or unknown is a :class:`UsageError`."""
    top = {name: text for name, (_, _, text) in ENTRIES.items()}
    if not argv or argv[0] in ("-h", "--help"):
        raise UsageError(
            "atla-ms: language-conditioned meta-learning of robot tool manipulation (ATLA) on ManiSkill3 and Ray\n\n"
            + _usage(top, "atla-ms", "COMMAND"),
            status=0 if argv else 2,
        )
    name, rest = argv[0], argv[1:]
    if name not in ENTRIES:
        raise UsageError(f"error: unknown command {name!r}: choose one of {', '.join(ENTRIES)} (atla-ms --help)")
    module, command, _ = ENTRIES[name]
    commands = _commands(module)
    if command is not None:
        return f"atla-ms {name}", commands[command], rest
    actions = {action: c.help for action, c in commands.items()}
    if not rest or rest[0] in ("-h", "--help"):
        raise UsageError(_usage(actions, f"atla-ms {name}", "ACTION"), status=0 if rest else 2)
    if rest[0] not in commands:
        raise UsageError(f"error: unknown action {rest[0]!r} of atla-ms {name}: choose one of {', '.join(commands)}")
    return f"atla-ms {name} {rest[0]}", commands[rest[0]], rest[1:]


class UsageError(Exception):
    def __init__(self, text: str, status: int = 2):
        super().__init__(text)
        self.status = status


def parse(command: Command, argv: list[str], prog: str):
    import tyro

    return tyro.cli(
        command.options,
        args=argv,
        prog=prog,
        description=command.description or command.help,
        config=(tyro.conf.OmitSubcommandPrefixes,),
    )


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        prog, command, rest = resolve(argv)
    except UsageError as exc:
        print(exc, file=sys.stdout if exc.status == 0 else sys.stderr)
        return exc.status
    try:
        options = parse(command, rest, prog)  # tyro prints its own usage errors and exits with 2
        return command.run(options)
    except (UserFacingError, FileExistsError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
