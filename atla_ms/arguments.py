"""Command-line value types shared by the configs that tyro parses: a comma-separated list
(``--methods atla,at,sac``), which reads as a tuple. Light on purpose (tyro only)."""

from __future__ import annotations

from typing import Annotated, TypeVar

import tyro

T = TypeVar("T")


def split_commas(args: list[str]) -> tuple[str, ...]:
    """``["atla,at", "sac"]`` -> ``("atla", "at", "sac")``; empty items are dropped."""
    return tuple(item.strip() for arg in args for item in arg.split(",") if item.strip())


CommaSeparated = Annotated[
    tuple[T, ...],
    tyro.constructors.PrimitiveConstructorSpec(
        nargs=1,
        metavar="A,B,...",
        instance_from_str=split_commas,
        is_instance=lambda value: isinstance(value, tuple),
        str_from_instance=lambda value: [",".join(map(str, value))],
    ),
]
"""A tuple given on the command line as one comma-separated word."""
