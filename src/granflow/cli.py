"""The ``granflow`` command line. Thin: each command calls a function of a sub-package.

User errors (``GranflowError``) print one line to stderr and exit with code 2.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path
from typing import List, Optional

import typer

from .errors import GranflowError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="granflow: granular-fluid continuum, particles and experiment analysis.")


def user_errors(fn):
    """Turn GranflowError into a one-line message and exit code 2 (no traceback)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except GranflowError as exc:
            typer.echo(f"granflow: error: {exc}", err=True)
            raise typer.Exit(2) from None
        except PermissionError as exc:
            typer.echo(f"granflow: error: cannot write '{exc.filename}': permission denied", err=True)
            raise typer.Exit(2) from None
        except OSError as exc:
            if exc.errno == 28:  # ENOSPC
                typer.echo(f"granflow: error: no space left on device writing '{exc.filename}'", err=True)
                raise typer.Exit(2) from None
            raise

    return wrapper


@app.callback()
def _main() -> None:
    """granflow: granular-fluid continuum, particles and experiment analysis."""


def main() -> None:  # pragma: no cover - entry point helper
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
