"""The package version (one place: pyproject reads it, run files and checkpoints record it)."""

__version__ = "0.1.0"
