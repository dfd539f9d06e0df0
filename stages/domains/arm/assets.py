"""Where the Sawyer robot's scene files live: the installed `metaworld` package, read as data only."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

PACKAGE = "metaworld"
PINNED_VERSION = "3.1.1"
INSTALL_HINT = f"run `make install` or `pip install --no-deps {PACKAGE}=={PINNED_VERSION}`"


class MissingAssets(RuntimeError):
    """The Sawyer scene files are not installed."""


def sawyer_assets() -> Path:
    """The `assets` folder of the installed package, found from its metadata without importing its code."""
    try:
        distribution = metadata.distribution(PACKAGE)
    except metadata.PackageNotFoundError as error:
        message = f"the arm domain needs the Sawyer scene files of {PACKAGE}; {INSTALL_HINT}"
        raise MissingAssets(message) from error
    folder = Path(str(distribution.locate_file(f"{PACKAGE}/assets")))
    if not (folder / "objects" / "assets" / "xyz_base.xml").is_file():
        raise MissingAssets(f"{folder} lacks the Sawyer scene files; {INSTALL_HINT}")
    return folder
