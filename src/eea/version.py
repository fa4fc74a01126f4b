"""The package's version (one place; ``eea --version``, run.json and checkpoints read it)."""

__version__ = "0.18.0"
