"""What every command does around its stage: store, device, resolving inputs, printing results."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo, Store, default_store_root
from stages.core import progress
from stages.core.runner import StageOutcome

if TYPE_CHECKING:
    import torch

DEVICES = ("auto", "cpu", "cuda")


@dataclass
class Session:
    store: Store
    json_mode: bool
    silent: bool = False
    """Prints no result: a process other than rank 0 of a `torchrun` launch."""

    @classmethod
    def open(cls, store: Path | None, json_mode: bool, quiet: bool) -> Session:
        from stages.training.distributed import is_follower

        follower = is_follower()
        progress.configure(quiet or follower)
        root = store or default_store_root()
        if root.exists() and not root.is_dir():
            raise HtmError(
                f"the store {root} is a file, not a folder; pass --store with a folder (created if missing)"
            )
        return cls(Store(root), json_mode, silent=follower)

    def resolve(self, ref: str | None, kind: str, domain: str | None = None) -> ArtifactInfo:
        info = self.store.resolve(ref, kind, domain)
        if ref is None:
            progress.log(f"using the newest {kind}: {info.id}")
        return info

    def emit(self, outcome: StageOutcome, **extra: Any) -> None:
        """One JSON object, or a human summary on stderr and the artifact path as stdout's last line."""
        payload = {**outcome.as_json(), **extra}
        if self.silent:
            return
        if self.json_mode:
            print(json.dumps(payload, default=_plain))
            return
        status = "cached" if outcome.cached else ("resumed" if outcome.resumed else "computed")
        details = ", ".join(f"{k}={v}" for k, v in payload.items() if k not in ("artifact", "id", "kind"))
        progress.log(f"{outcome.info.kind} {outcome.info.id} ({status}): {details}")
        print(outcome.info.path)

    def emit_data(self, payload: dict[str, Any], last_line: str) -> None:
        if self.silent:
            return
        if self.json_mode:
            print(json.dumps(payload, default=_plain))
        else:
            print(last_line)


def _plain(value: Any) -> Any:
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def checked_domain(name: str) -> str:
    """The name of a known domain; a one-line error naming the known ones otherwise."""
    from stages.domains import domain_names

    if name not in domain_names():
        raise HtmError(f"unknown domain {name!r}; known: {', '.join(domain_names())}")
    return name


def device(name: str) -> torch.device:
    if name not in DEVICES:
        raise HtmError(f"unknown device {name!r}; choose one of {', '.join(DEVICES)}")
    from stages.core.device import choose_device

    return choose_device(name)
