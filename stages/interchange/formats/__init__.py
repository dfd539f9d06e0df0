"""One module per format, each with `read(source, keys) -> Recording` and `write(recording, out)`; the
optional libraries are imported only inside the modules that need them."""

from __future__ import annotations

from types import ModuleType

from artifacts.errors import HtmError

FORMATS = ("lerobot", "minari", "robomimic", "ogbench", "folder")


def format_module(name: str) -> ModuleType:
    if name not in FORMATS:
        raise HtmError(f"unknown format {name!r}; choose one of {', '.join(FORMATS)}")
    from importlib import import_module

    return import_module(f"stages.interchange.formats.{name}")
