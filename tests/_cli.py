"""The one in-process runner of the console entry point shared by the command-line tests
(``tests`` is on pytest's ``pythonpath``: ``from _cli import run_cli``)."""

from __future__ import annotations

import contextlib
import io
import sys


def run_cli(args) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of ``contactpatch ARGS`` through the real entry point
    (``contactpatch.cli.main``); a ``SystemExit`` without a code is 0, a non-integer one 1."""
    from contactpatch.cli import main

    old, sys.argv = sys.argv, ["contactpatch", *map(str, args)]
    out, err, code = io.StringIO(), io.StringIO(), 0
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main()
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        sys.argv = old
    return code, out.getvalue(), err.getvalue()


def run_cli_merged(args) -> tuple[int, str]:
    """(exit code, stdout + stderr) of ``contactpatch ARGS``: for tests that read one stream."""
    code, out, err = run_cli(args)
    return code, out + err
