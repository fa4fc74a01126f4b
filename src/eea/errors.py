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
