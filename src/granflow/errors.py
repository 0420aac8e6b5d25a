"""User-facing errors: the CLI prints their one-line message and exits with code 2."""


class GranflowError(Exception):
    """Base of errors caused by user input (bad config, bad file, impossible request)."""


class InputError(GranflowError, ValueError):
    """Bad input data (tracks, frames, trajectories): the message names field, value, range."""


class SolverError(GranflowError, RuntimeError):
    """A run that cannot continue: the message names time, place and cause."""
