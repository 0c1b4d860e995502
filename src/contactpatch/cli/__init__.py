"""The ``contactpatch`` command line: a thin typer app over the library.

Each command group lives in its own module, which declares its top-level commands
(``COMMANDS``: name -> function) or its sub-app (``GROUP``, a typer app); this module adds them
to :data:`app` in the order of ``_GROUPS``, which is the order of ``--help``. A user's mistake
(:class:`contactpatch.errors.InputError`) becomes one line on stderr and exit code 2, without a
traceback; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import sys

import typer

from contactpatch import __version__
from contactpatch.errors import InputError

app = typer.Typer(
    name="contactpatch",
    help="Tyre forces, friction peak, vehicle speed and smart-tyre forces, estimated online; "
    "and the virtual test bench to score them.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

_GROUPS = ("tyre", "bench", "sensors", "estimate", "convert", "smart_tyre", "report", "demo",
           "campaign", "warmup", "live", "replay")


def _version(value: bool) -> None:
    if value:
        typer.echo(f"contactpatch {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """contactpatch command line."""


def _register_all() -> None:
    import importlib

    for name in _GROUPS:
        module = importlib.import_module(f"contactpatch.cli.{name}")
        for command, function in getattr(module, "COMMANDS", {}).items():
            app.command(command)(function)
        group = getattr(module, "GROUP", None)
        if group is not None:
            app.add_typer(group, name=group.info.name)
    from contactpatch.cli._common import escape_help

    escape_help(app)  # "[km/h]" in a help text is a unit, not rich markup


_register_all()


def main() -> None:
    """Entry point of the console script: a user's mistake is one line on stderr, exit 2.

    A command that will compile numba kernels (a cold cache) says so on stderr before it
    starts, and shows a spinner while it compiles (:mod:`contactpatch.cli._compile`).
    """
    from contactpatch.cli import _compile
    from contactpatch.cli._common import err, print_error

    notice = _compile.start(err, sys.argv[1:])
    try:
        app()
    except InputError as exc:
        notice.close()
        from contactpatch.cli._common import option_names

        print_error(exc, option_names(app))
        sys.exit(2)
    finally:
        notice.close()
