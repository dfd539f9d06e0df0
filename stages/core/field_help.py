"""The docstring under a config field, which is its command-line help."""

from __future__ import annotations

import ast
import inspect
import textwrap
from functools import cache


@cache
def _docstrings(cls: type) -> dict[str, str]:
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs: dict[str, str] = {}
    for node, following in zip(body, body[1:], strict=False):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(following, ast.Expr)
            and isinstance(following.value, ast.Constant)
            and isinstance(following.value.value, str)
        ):
            docs[node.target.id] = following.value.value.strip()
    return docs


def field_help(cls: type, name: str) -> str:
    """The docstring under a config field (in its class or the config it extends): the single source of
    its CLI help."""
    for owner in cls.__mro__:
        if owner is not object and name in (docs := _docstrings(owner)):
            return docs[name]
    raise KeyError(f"{cls.__name__}.{name} has no docstring")
