"""User-facing errors: the CLI prints their one-line message and exits with code 2."""


class GranflowError(Exception):
    """Base of errors caused by user input (bad config, bad file, impossible request).

    The message is kept to one line: control characters from user input are escaped.
    """

    def __init__(self, *args):
        if args:
            msg = str(args[0]).replace("\r", "\\r").replace("\n", "\\n")
            args = (msg, *args[1:])
        super().__init__(*args)


class InputError(GranflowError, ValueError):
    """Bad input data (tracks, frames, trajectories): the message names field, value, range."""


class SolverError(GranflowError, RuntimeError):
    """A run that cannot continue: the message names time, place and cause."""
