"""`htm doctor` and `htm --version`: installed package versions against the pinned ones, and the hardware."""

from __future__ import annotations

import json
import os
import sys
from dataclasses import asdict, dataclass
from importlib import metadata, resources
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from artifacts.errors import HtmError
from htmcli import __version__
from htmcli.options import JsonOpt

PINS_FILE = "constraints.txt"
RESULTS_DOC = "docs/results.md"
GL_DEFAULT = "unset: MuJoCo picks glfw, which needs a display"


@dataclass(frozen=True)
class PinCheck:
    name: str
    pinned: str
    installed: str | None

    @property
    def status(self) -> str:
        if self.installed is None:
            return "MISSING"
        return "OK" if same_version(self.pinned, self.installed) else "DIFFERS"


def same_version(pinned: str, installed: str) -> bool:
    """Whether an installed version is the pinned one; a pin without a local label (`+cpu`) matches any."""
    if "+" in pinned:
        return installed == pinned
    return installed.partition("+")[0] == pinned


def parse_pins(text: str) -> dict[str, str]:
    """The `name==version` lines of a constraints file, in file order."""
    pins: dict[str, str] = {}
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.partition("#")[0].strip()
        if not line:
            continue
        name, separator, version = line.partition("==")
        if not separator or not name.strip() or not version.strip():
            raise HtmError(f"{PINS_FILE} line {number} is not name==version: {raw!r}")
        pins[name.strip()] = version.strip()
    return pins


def pinned_versions() -> dict[str, str]:
    try:
        text = resources.files("htmcli").joinpath(PINS_FILE).read_text(encoding="utf-8")
    except OSError as exc:
        raise HtmError(f"the pinned versions ({PINS_FILE}) are not installed with htm: {exc}") from exc
    return parse_pins(text)


def installed_version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def check_pins(pins: dict[str, str]) -> list[PinCheck]:
    return [PinCheck(name, pinned, installed_version(name)) for name, pinned in pins.items()]


def differs_warning(checks: list[PinCheck]) -> str | None:
    """One line naming every package whose installed version is not the pinned one, or None."""
    differing = [check for check in checks if check.status == "DIFFERS"]
    if not differing:
        return None
    measured = ", ".join(f"{check.name}=={check.pinned}" for check in differing)
    found = ", ".join(f"{check.name}=={check.installed}" for check in differing)
    return (
        f"htm: warning: figures in {RESULTS_DOC} were measured with {measured}; this environment has {found}"
    )


def warn_if_differs(checks: list[PinCheck]) -> None:
    warning = differs_warning(checks)
    if warning is not None:
        print(warning, file=sys.stderr)


def mujoco_gl() -> str:
    return os.environ.get("MUJOCO_GL") or GL_DEFAULT


def cpu_fast_bf16() -> bool:
    from stages.core.precision import cpu_has_fast_bf16

    return cpu_has_fast_bf16()


def torch_device() -> str:
    try:
        import torch
    except ImportError:
        return "none: torch is not installed"
    if torch.cuda.is_available():
        return f"cuda ({torch.cuda.get_device_name(0)})"
    return "cpu"


def environment() -> dict[str, Any]:
    return {"mujoco_gl": mujoco_gl(), "cpu_fast_bf16": cpu_fast_bf16(), "torch_device": torch_device()}


def print_table(checks: list[PinCheck], machine: dict[str, Any]) -> None:
    table = Table("package", "pinned", "installed", "status", box=None)
    for check in checks:
        table.add_row(check.name, check.pinned, check.installed or "-", check.status)
    console = Console(width=200)
    console.print(f"htm {__version__}")
    console.print(table)
    console.print(f"MuJoCo GL backend (MUJOCO_GL): {machine['mujoco_gl']}")
    bf16 = "yes" if machine["cpu_fast_bf16"] else "no"
    console.print(f"CPU bfloat16 matrix instructions (AMX or AVX-512 BF16): {bf16}")
    console.print(f"torch device: {machine['torch_device']}")


def doctor_command(json_out: JsonOpt = False) -> None:
    """Compare the installed packages with the versions pinned in htm's constraints.txt (the ones the figures
    in docs/results.md were measured with) and show the MuJoCo GL backend, the CPU's bfloat16 support and
    torch's device. A differing version is a warning on stderr, not a failure."""
    checks = check_pins(pinned_versions())
    machine = environment()
    if json_out:
        packages = [{**asdict(check), "status": check.status} for check in checks]
        print(json.dumps({"htm": __version__, "packages": packages, **machine}))
    else:
        print_table(checks, machine)
    warn_if_differs(checks)


def print_version(value: bool) -> None:
    if not value:
        return
    print(f"htm {__version__}")
    warn_if_differs(check_pins(pinned_versions()))
    raise typer.Exit()


VersionOpt = Annotated[
    bool,
    typer.Option("--version", help="Print htm's version and exit.", callback=print_version, is_eager=True),
]


def root_options(version: VersionOpt = False) -> None:
    """Options that come before the command name."""
