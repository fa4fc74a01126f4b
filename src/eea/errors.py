"""Errors that the command line turns into one-line messages."""

from __future__ import annotations


class EeaError(Exception):
    """Base class of every error the user can cause (bad input, bad files).

    The CLI prints ``str(error)`` on one line and exits with status 2, without a traceback.
    """


class ConfigError(EeaError):
    """A configuration or target file, or a command-line value, is invalid."""


class RunDirError(EeaError):
    """A run directory cannot be used (missing, not writable, already holds a run)."""


class LockedError(EeaError):
    """A run or replication directory is already being written by another process."""


class WriteError(EeaError):
    """The machine failed a write (disk full, read-only, permission, I/O error).

    The CLI prints it on one line and exits with status 3: nothing already written is
    damaged, and the run continues once the cause is fixed.
    """

    exit_status = 3


class Stopped(BaseException):
    """SIGTERM arrived: the process stops as cleanly as for Ctrl-C (a `KeyboardInterrupt`).

    A `BaseException`, so that no ``except Exception`` on the way swallows it.
    """

    exit_status = 143
