"""What the command lines share: output paths checked when the arguments are parsed, and plain help text.

Used by ``python -m ecs_loco`` (walk, course, bench) and ``python -m demo_game``.
"""

from __future__ import annotations

import argparse
import os
import re

_ROLE = re.compile(r":[a-z]+(?::[a-z]+)?:`~?([^`]+)`")
_LITERAL = re.compile(r"``([^`]+)``")


def output_file(path: str) -> str:
    """An ``argparse`` type for a file the command will write: its folder exists and is writable.

    Checked when the arguments are parsed, so a bad path fails before any work
    starts. Returns ``path`` unchanged; raises ``argparse.ArgumentTypeError``
    (argparse reports it as a usage error, exit status 2) when ``path`` is
    empty or an existing directory, or its folder is missing or not writable.
    """
    if not path:
        raise argparse.ArgumentTypeError("the path is empty")
    if os.path.isdir(path):
        raise argparse.ArgumentTypeError(f"{path!r} is a directory, not a file")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise argparse.ArgumentTypeError(f"the folder {folder!r} of {path!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"the folder {folder!r} of {path!r} is not writable")
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise argparse.ArgumentTypeError(f"{path!r} exists and is not writable")
    return path


def output_dir(path: str) -> str:
    """An ``argparse`` type for a folder the command will create or fill: its nearest existing part is a writable
    folder.

    Returns ``path`` unchanged; raises ``argparse.ArgumentTypeError`` when
    ``path`` is empty, names an existing file, or the nearest existing folder
    on the way to it is not writable.
    """
    if not path:
        raise argparse.ArgumentTypeError("the path is empty")
    existing = os.path.abspath(path)
    while not os.path.exists(existing):
        existing = os.path.dirname(existing)
    if not os.path.isdir(existing):
        raise argparse.ArgumentTypeError(f"{existing!r} on the way to {path!r} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"the folder {existing!r} for {path!r} is not writable")
    return path


def plain(text: str) -> str:
    """``text`` for a terminal: reST inline literals (double backticks) and roles (``:mod:``, ``:class:``, ...)
    reduced to the text they mark."""
    return _LITERAL.sub(r"\1", _ROLE.sub(r"\1", text))
