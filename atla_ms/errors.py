"""The base of every error that bad input can cause: the CLI prints these as one line."""


class UserFacingError(Exception):
    """Raised for bad input (a missing file, an unknown name, a broken checkpoint ...); the
    message names the problem and the fix."""
