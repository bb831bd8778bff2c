"""Run the benchmarks and print every figure next to its same-run baseline.

.venv/bin/python -m benchmarks.run            # all benchmarks
.venv/bin/python -m benchmarks.run tools      # one group
.venv/bin/python -m benchmarks.run --quick    # smaller sizes
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform

GROUPS = {
    "tools": "benchmarks.bench_tools",
    "tasks": "benchmarks.bench_tasks",
    "language": "benchmarks.bench_language",
    "learners": "benchmarks.bench_learners",
    "runtime": "benchmarks.bench_runtime",
    "mainjob": "benchmarks.bench_mainjob",
    "eval": "benchmarks.bench_eval",
    "throughput": "benchmarks.bench_throughput",
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("groups", nargs="*", help=f"benchmark groups: {', '.join(GROUPS)} (default: all)")
    parser.add_argument("--quick", action="store_true", help="smaller sizes for a fast look")
    args = parser.parse_args()
    unknown = sorted(set(args.groups) - set(GROUPS))
    if unknown:
        parser.error(f"unknown benchmark group(s) {', '.join(unknown)}; choose from {', '.join(GROUPS)}")
    print(f"# {platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} cpus")
    for group in args.groups or GROUPS:
        print(f"\n## {group}")
        for figure in importlib.import_module(GROUPS[group]).run(quick=args.quick):
            print(figure.line(), flush=True)


if __name__ == "__main__":
    main()
