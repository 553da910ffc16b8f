"""Errors that name the file or parameter at fault."""

from __future__ import annotations


class MotionError(ValueError):
    """A motion source that cannot be read: names the source and the problem."""

    def __init__(self, source: object, problem: str) -> None:
        self.source = str(source)
        self.problem = problem
        super().__init__(f"{self.source}: {problem}")
