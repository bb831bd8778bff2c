"""``atla-ms doctor``: the stack's versions, and whether SAPIEN can render here."""

from __future__ import annotations

from dataclasses import dataclass

from atla_ms.cli import Command


@dataclass(frozen=True)
class Doctor:
    quiet: bool = False
    """Print one line unless something is wrong."""


def doctor(o: Doctor) -> int:
    from atla_ms import doctor as checks

    return checks.main(quiet=o.quiet)


COMMANDS = {"doctor": Command(Doctor, doctor, "print versions and check that SAPIEN can render here")}
