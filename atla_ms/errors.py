"""The project's errors, in one module at the bottom of the import graph, so that any layer
can raise them without importing another layer.

Every error bad input can cause derives from :class:`UserFacingError`; the CLI prints it as
one ``error:`` line (the message names the problem and the fix) and exits with status 2.
Errors that mean a bug or a broken install (``ToolLoadError`` in tools/loader.py,
``DecompositionError`` in tools/convex.py) are plain ``RuntimeError``s beside their code and
keep their traceback; ``GeneratorError`` (language/describe.py) refines ``LanguageError`` for
the description generator's endpoint.
"""


class UserFacingError(Exception):
    """Raised for bad input (a missing file, an unknown name, a broken checkpoint ...); the
    message names the problem and the fix."""


class ConfigError(ValueError, UserFacingError):
    """A configuration that cannot run (unknown method, task, mode, an impossible value ...)."""


class ToolError(ValueError, UserFacingError):
    """Bad tool input (unknown name, unreadable mesh, ...): the message says what to do."""


class LanguageError(ValueError, UserFacingError):
    """Bad language input (a tool without descriptions, an unknown feature, ...)."""


class CheckpointError(ValueError, UserFacingError):
    """A checkpoint or run directory that is missing, broken or made for something else."""


class NonFiniteError(ValueError, UserFacingError):
    """NaN or infinity in collected data; the message says where it came from."""


class EvaluationError(ValueError, UserFacingError):
    """A run that cannot be evaluated (missing, no checkpoint, unknown tool)."""


class UserError(UserFacingError):
    """Bad command-line input found by a command handler (an empty --describe, ...)."""
