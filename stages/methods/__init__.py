"""The planning methods that `htm evaluate --methods` compares, looked up by name.

Each module of this package that defines `METHODS` (a list of objects keeping the `Method` protocol)
contributes them; adding a method means adding a module.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterable
from functools import cache

from artifacts.errors import HtmError
from stages.domains import domain_spec
from stages.methods.base import Method, MethodContext

DEFAULT_METHODS = ("htm",)


@cache
def registry() -> dict[str, Method]:
    methods: dict[str, Method] = {}
    for module_info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{module_info.name}")
        for method in getattr(module, "METHODS", []):
            if method.name in methods:
                raise RuntimeError(f"two methods are named {method.name!r}")
            methods[method.name] = method
    return methods


def method_names() -> list[str]:
    return sorted(registry())


def parse_methods(text: str) -> tuple[str, ...]:
    """Comma-separated method names, checked and without repeats, in the order given."""
    names = tuple(dict.fromkeys(name.strip() for name in text.split(",") if name.strip()))
    if not names:
        raise HtmError(f"--methods names no method; choose from {', '.join(method_names())}")
    unknown = [name for name in names if name not in registry()]
    if unknown:
        raise HtmError(f"unknown method {', '.join(unknown)}; choose from {', '.join(method_names())}")
    return names


def get_method(name: str) -> Method:
    return registry()[name]


def unsupported(method: Method, domain: str) -> str | None:
    """Why a method cannot run on a domain, or None when it can."""
    colour = domain_spec(domain).agent_colour
    if "green_agent" in method.needs and colour != "green":
        return f"{method.name} follows a green agent and the {domain} domain's agent is {colour}"
    return None


def refuse_unsupported(methods: Iterable[Method], domain: str) -> None:
    """One line naming the first method that cannot run on the domain (HtmError)."""
    for method in methods:
        if reason := unsupported(method, domain):
            raise HtmError(f"{reason}; leave it out of --methods")


__all__ = [
    "DEFAULT_METHODS",
    "Method",
    "MethodContext",
    "get_method",
    "method_names",
    "parse_methods",
    "refuse_unsupported",
    "unsupported",
]
