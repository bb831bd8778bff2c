"""The package's shape: layers that only point down, no import cycle, choices in step with
what implements them, lint-clean code."""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from atla_ms.choices import Budget, MethodName, TaskName, options

PACKAGE = Path(__file__).resolve().parents[1] / "atla_ms"

#: Lower numbers are lower layers; a module may import its own layer's package and lower ones.
LAYERS = {
    "errors": 0,
    "atomic": 0,
    "choices": 0,
    "paths": 0,
    "arguments": 0,
    "tools": 1,
    "tasks": 2,
    "language": 2,
    "learners": 3,
    "runtime": 4,
    "eval": 5,
    "doctor": 6,
    "cli": 7,
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> list[tuple[str, bool]]:
    """(imported atla_ms module, whether at module level) for each import in ``path``."""
    tree = ast.parse(path.read_text())
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("atla_ms"):
            found.append((node.module, id(node) in top))
        elif isinstance(node, ast.Import):
            found += [(a.name, id(node) in top) for a in node.names if a.name.startswith("atla_ms")]
    return found


def _graph() -> dict[str, list[tuple[str, bool]]]:
    return {_module_name(p): _imports(p) for p in PACKAGE.rglob("*.py")}


def _layer(module: str) -> tuple[str, int]:
    part = module.split(".")[1] if "." in module else "errors"
    return part, LAYERS[part]


def test_every_import_points_down_or_sideways_within_its_package():
    upward = []
    for module, imports in _graph().items():
        if module == "atla_ms":
            continue
        part, layer = _layer(module)
        for target, _ in imports:
            target_part, target_layer = _layer(target)
            if target_layer > layer or (target_layer == layer and target_part != part and layer > 0):
                upward.append(f"{module} -> {target}")
    assert not upward, "imports against the layering: " + ", ".join(upward)


def test_the_module_level_import_graph_has_no_cycle():
    graph = {m: [t for t, top in imports if top] for m, imports in _graph().items()}
    state: dict[str, int] = {}

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in graph.get(module, []):
            # importing a.b.c also runs a and a.b: their __init__ files count, except the
            # packages the importer lives in (already running when it runs)
            for prefix in [".".join(target.split(".")[: i + 1]) for i in range(target.count(".") + 1)]:
                if prefix not in graph or prefix == module or module.startswith(prefix + "."):
                    continue
                assert state.get(prefix) != 1, "import cycle: " + " -> ".join([*path, module, prefix])
                if prefix not in state:
                    visit(prefix, [*path, module])
        state[module] = 2

    for module in graph:
        if module not in state:
            visit(module, [])


def test_every_module_is_short_enough_to_read():
    """One concept per module: none over 450 lines (the tool facts are data, under assets/)."""
    long = {
        str(p.relative_to(PACKAGE)): n for p in PACKAGE.rglob("*.py") if (n := len(p.read_text().splitlines())) > 450
    }
    assert not long, f"modules over 450 lines: {long}"


def test_choices_are_in_step_with_what_implements_them():
    from atla_ms.eval.budgets import BUDGETS
    from atla_ms.learners.methods import METHODS
    from atla_ms.tasks import TASKS

    assert options(TaskName) == tuple(TASKS)
    assert options(MethodName) == tuple(METHODS)
    assert options(Budget) == tuple(BUDGETS)


def test_the_top_level_help_says_what_each_command_says_of_itself():
    """ENTRIES repeats each command's help so that ``atla-ms --help`` imports no group; the two
    must not drift apart."""
    from atla_ms.cli import ENTRIES, _commands

    for name, (module, command, text) in ENTRIES.items():
        if command is not None:
            assert _commands(module)[command].help == text, name


def test_every_benchmark_group_imports_and_the_readme_names_it():
    """The groups run by hand, not in the suite: an import one lost would otherwise go unseen."""
    import importlib

    from benchmarks.run import GROUPS

    readme = (PACKAGE.parent / "README.md").read_text()
    assert re.search(r"benchmarks\.run \[([a-z|]+)\]", readme).group(1).split("|") == list(GROUPS)
    for module in GROUPS.values():
        importlib.import_module(module)


@pytest.mark.skipif(shutil.which("ruff", path=str(Path(sys.executable).parent)) is None, reason="ruff not installed")
def test_ruff_finds_nothing():
    ruff = shutil.which("ruff", path=str(Path(sys.executable).parent))
    root = PACKAGE.parent
    for args in (["format", "--check", "."], ["check", "."]):
        result = subprocess.run([ruff, *args], cwd=root, capture_output=True, text=True)
        assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]


def _requirements() -> list:
    """pyproject's dependencies and its dev extra, as packaging Requirements."""
    import tomllib

    from packaging.requirements import Requirement

    project = tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())["project"]
    return [Requirement(line) for line in project["dependencies"] + project["optional-dependencies"]["dev"]]


def test_constraints_pin_every_dependency_inside_pyproject_bounds():
    """setup.sh installs with constraints.txt: a bound changed in pyproject without remaking
    the file would make a fresh install unresolvable, so every requirement has a pin it allows."""
    from packaging.utils import canonicalize_name

    pins = {}
    for line in (PACKAGE.parent / "constraints.txt").read_text().splitlines():
        if line and not line.startswith("#"):
            name, version = line.split("==")
            pins[canonicalize_name(name)] = version
    for req in _requirements():
        name = canonicalize_name(req.name)
        assert name in pins, f"{req.name} has no pin: run scripts/freeze_constraints.py"
        assert req.specifier.contains(pins[name], prereleases=True), f"pin {req.name}=={pins[name]} outside {req}"
    # setup.sh installs torch first, by its own pin: a different one would have the constrained
    # install replace the CPU build with whatever the index resolves
    setup_torch = set(re.findall(r"torch_version=([\w.]+)", (PACKAGE.parent / "scripts" / "setup.sh").read_text()))
    assert setup_torch == {pins["torch"]}, (
        f"setup.sh installs torch {setup_torch}, constraints.txt pins {pins['torch']}"
    )


def test_freezing_pins_the_installed_dependency_tree_only():
    sys.path.insert(0, str(PACKAGE.parent / "scripts"))
    try:
        from freeze_constraints import dependency_closure
    finally:
        sys.path.pop(0)
    from importlib import metadata

    from packaging.utils import canonicalize_name

    pins = dependency_closure("atla-ms", {"dev"})
    for req in _requirements():
        assert pins[canonicalize_name(req.name)] == metadata.version(req.name).split("+")[0]
    assert "pip" not in pins and "atla-ms" not in pins, "pip and the project itself are not dependencies"
    assert "pytest" not in dependency_closure("atla-ms", set()), "without the dev extra, no test tools"
