"""The command line's own lines on stderr beside the results: ``wrote FILE`` for each file a
command writes, and short notes (what ``evaluate`` skipped). ``-q`` silences them; ``--json``
does not (stdout stays the JSON, these go to stderr)."""

from __future__ import annotations

import argparse
import os
import sys


def note(args: argparse.Namespace, message: str) -> None:
    """Print ``qnav COMMAND: message`` on stderr unless ``-q``."""
    if not getattr(args, "log_quiet", False):
        command = getattr(args, "command", None)
        print(f"qnav {command}: {message}" if command else f"qnav: {message}", file=sys.stderr, flush=True)


def wrote(args: argparse.Namespace, path: str | os.PathLike[str], what: str = "") -> None:
    """Say that ``path`` was written (``what``: a few words on its content, e.g. ``the path``)."""
    note(args, f"wrote {os.fspath(path)}" + (f" ({what})" if what else ""))
