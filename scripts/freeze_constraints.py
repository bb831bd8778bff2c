"""Write constraints.txt: the exact versions of atla-ms's dependency tree in this environment,
for scripts/setup.sh to install on the next fresh machine.

Unpinned dependencies let a new upstream release change a fresh install (manifold3d 4.0
triangulated two tools' booleans differently and failed the suite in a fresh clone). Run
this from an environment the suite passes in, then commit the file:

    .venv/bin/python scripts/freeze_constraints.py [--out constraints.txt]

Only the packages that atla-ms[dev] needs, directly or through others, are written, not
whatever else the environment holds. Local version labels (torch's ``+cpu``) are dropped:
``torch==2.13.0`` still matches the CPU build, and matches it on machines whose index
names it differently.
"""

from __future__ import annotations

import argparse
import sys
from importlib import metadata
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parent.parent
HEADER = """\
# Versions of atla-ms[dev]'s dependency tree that the test suite last passed with; setup.sh
# installs with them as pip constraints (ATLA_MS_CONSTRAINTS= turns that off).
# Remake from a passing environment: .venv/bin/python scripts/freeze_constraints.py
"""


def dependency_closure(root: str, extras: set[str]) -> dict[str, str]:
    """Installed name -> version for every distribution ``root[extras]`` needs, recursively."""
    pins: dict[str, str] = {}
    pending = [(root, frozenset(extras))]
    seen: set[tuple[str, frozenset[str]]] = set()
    while pending:
        name, wanted = pending.pop()
        if (canonicalize_name(name), wanted) in seen:
            continue
        seen.add((canonicalize_name(name), wanted))
        try:
            dist = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            continue  # a requirement whose marker holds but which is not installed: nothing to pin
        if canonicalize_name(name) != canonicalize_name(root):
            pins[canonicalize_name(dist.metadata["Name"])] = dist.version.split("+")[0]
        for line in dist.requires or []:
            req = Requirement(line)
            environments = [{"extra": e} for e in wanted] or [{"extra": ""}]
            if req.marker is None or any(req.marker.evaluate(env) for env in environments):
                pending.append((req.name, frozenset(req.extras)))
    return pins


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "constraints.txt")
    args = parser.parse_args(argv)
    try:
        metadata.distribution("atla-ms")
    except metadata.PackageNotFoundError:
        print("error: atla-ms is not installed here: run this with the project's .venv/bin/python", file=sys.stderr)
        return 2
    from atla_ms.atomic import write_text_atomic  # after the check: the error above names the fix

    pins = dependency_closure("atla-ms", {"dev"})
    body = "".join(f"{name}=={version}\n" for name, version in sorted(pins.items()))
    write_text_atomic(args.out, HEADER + body)
    print(f"wrote {len(pins)} pins to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
