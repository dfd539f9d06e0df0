"""The `htm` command-line interface."""

from artifacts.store import htm_version

__version__ = htm_version()
