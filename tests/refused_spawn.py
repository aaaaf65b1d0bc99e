"""A multiprocessing spawn context whose processes cannot start, for the tests that a
worker which never started leaves nothing to join (a fork limit, no file descriptors)."""

from __future__ import annotations

import multiprocessing
from types import SimpleNamespace


def refused_spawn(errno: int, message: str):
    """(context, pipes): context.Process(...).start() raises OSError(errno, message);
    context.Pipe() makes real pipes, each pair kept in `pipes` to check they were closed."""
    spawn = multiprocessing.get_context("spawn")
    pipes: list = []

    def pipe():
        pipes.append(spawn.Pipe())
        return pipes[-1]

    class Refused(spawn.Process):
        def start(self):
            raise OSError(errno, message)

    return SimpleNamespace(Pipe=pipe, Process=Refused), pipes
