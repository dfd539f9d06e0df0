"""`htm report --results`: the results page's tables written from a store's evaluations, each figure with
the artifacts it came from, their machine and commit. The page's prose is a template; each line
`<!-- htm:table DOMAIN -->` in it becomes that domain's table (methods by rows, means over seeds)."""

from __future__ import annotations

import re
from collections import defaultdict
from typing import Any

import h5py

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo, Store
from stages.evaluation.intervals import UNIT_RANGE, mean_interval
from stages.evaluation.report import PAPER_SUCCESS, Evaluation

MARKER = re.compile(r"^<!-- htm:table (\S+) -->$", re.M)
FIGURES = (("success_rate", "success"), ("feasibility", "feasibility"), ("plan_seconds", "s / plan"))


def seed_of(info: ArtifactInfo) -> int:
    return int(info.params.get("seed", 0))


def evaluations_by_domain(store: Store) -> dict[str, list[ArtifactInfo]]:
    """Per domain, the newest evaluation of each seed (by the store's newest first), seeds in order."""
    chosen: dict[str, dict[int, ArtifactInfo]] = defaultdict(dict)
    for info in store.list_artifacts("evaluation"):
        if info.stage == "evaluate":
            chosen[info.domain].setdefault(seed_of(info), info)
    return {domain: [by_seed[s] for s in sorted(by_seed)] for domain, by_seed in sorted(chosen.items())}


def _where(info: ArtifactInfo) -> tuple[str, str]:
    with h5py.File(info.path, "r") as f:
        return str(f.attrs.get("machine", "unknown machine")), str(
            f.attrs.get("commit", "")
        ) or "unknown commit"


def _figure(values: list[float], key: str) -> str:
    if not values:
        return "n/a"
    mean, low, high = mean_interval(values, (0.0, 1.0) if key in UNIT_RANGE else None)
    return f"{mean:.2f}" + (f" [{low:.2f}, {high:.2f}]" if len(values) > 1 else "")


def domain_table(domain: str, infos: list[ArtifactInfo]) -> str:
    """Methods by rows: each figure's mean over the seeds with its 95% interval, success per seed, the
    paper's success; below it the evaluations, their machine and commit."""
    read = [Evaluation.read(info) for info in infos]
    methods = list(dict.fromkeys(name for evaluation in read for name in evaluation.methods))
    seeds = [seed_of(info) for info in infos]
    paper = PAPER_SUCCESS.get(domain, {})
    head = " | ".join(label for _, label in FIGURES)
    lines = [
        f"| method | {head} | success per seed ({', '.join(map(str, seeds))}) | paper |",
        "| --- |" + " --- |" * (len(FIGURES) + 2),
    ]
    for name in methods:
        summaries = [e.summaries[name] for e in read if name in e.summaries]
        cells = []
        for key, _ in FIGURES:
            cells.append(_figure([float(s[key]) for s in summaries if s.get(key) is not None], key))
        per_seed = " / ".join(_rate(e.summaries.get(name, {})) for e in read)
        shown = f"{paper[name]:.2f}" if name in paper else "n/a"
        lines.append(f"| {name} | {' | '.join(cells)} | {per_seed} | {shown} |")
    places = sorted({_where(info) for info in infos})
    ids = ", ".join(f"{info.id} (seed {seed_of(info)})" for info in infos)
    machines = "; ".join(f"{m}, commit {c}" for m, c in places)
    lines += ["", f"Evaluations: {ids}. Measured on {machines}."]
    return "\n".join(lines)


def _rate(summary: dict[str, Any]) -> str:
    tasks = int(summary.get("tasks", 0))
    rate = summary.get("success_rate")
    return "n/a" if rate is None else f"{round(float(rate) * tasks)}/{tasks}"


def results_page(template: str, store: Store) -> str:
    """The template with each table marker replaced by its domain's table from the store."""
    by_domain = evaluations_by_domain(store)
    missing = [d for d in MARKER.findall(template) if d not in by_domain]
    if missing:
        known = ", ".join(by_domain) or "none"
        raise HtmError(
            f"the store holds no evaluation of {', '.join(missing)} (it has: {known}); run the sweep first"
        )
    if not MARKER.search(template):
        raise HtmError(
            "the template has no table marker; put a line <!-- htm:table DOMAIN --> where a table goes"
        )
    return MARKER.sub(lambda m: domain_table(m.group(1), by_domain[m.group(1)]), template)
