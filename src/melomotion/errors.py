"""Exceptions raised by melomotion.

Every error a user can cause derives from :class:`MelomotionError`; the command line turns it into
a one-line message and exit code 2. Messages name the file (when there is one) and what is wrong,
with the allowed range and the bad value where that applies.
"""

from __future__ import annotations

import os


class MelomotionError(Exception):
    """Root of every error melomotion raises on purpose."""


class InputError(MelomotionError, ValueError):
    """A file or value given to melomotion cannot be used.

    Parameters
    ----------
    path : str or os.PathLike or None
        The file at fault, if any.
    problem : str
        What is wrong with it, in a few words.
    """

    def __init__(self, path: str | os.PathLike | None, problem: str):
        self.path = None if path is None else os.fspath(path)
        # one line, whatever a library put in its message
        self.problem = " ".join(str(problem).split()) if "\n" in str(problem) else problem
        super().__init__(f"{self.path}: {self.problem}" if self.path else self.problem)

    def __reduce__(self):
        # rebuilt from its own arguments, not the message: raised in a worker process (a pool,
        # the studio's children), it reaches the parent whole, not as an unpickling error
        return type(self), (self.path, self.problem)


class RobotError(InputError):
    """A robot description is invalid or unknown."""


class PerformanceError(InputError):
    """A performance file or object breaks its schema or the robot's limits."""


class OutputError(MelomotionError, OSError):
    """An output file cannot be written."""

    def __init__(self, path: str | os.PathLike, problem: str):
        self.path = os.fspath(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")

    def __reduce__(self):
        return type(self), (self.path, self.problem)
