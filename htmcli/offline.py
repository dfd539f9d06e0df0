"""`htm evaluate-offline`: plans on a dataset with no simulator, judged against the data."""

from __future__ import annotations

from typing import Annotated

import typer

from htmcli.fields import STAGE, Common, ConfigOption, Overrides, fields_of, with_options
from htmcli.options import ConnectivityRef
from htmcli.planning import MEMORY_OPTIONS, planning_settings
from stages.evaluation.offline import OfflineConfig
from stages.settings.specs import Models

OFFLINE_OPTIONS = (
    ConfigOption(OfflineConfig, "n_tasks", 1, flag="--tasks"),
    ConfigOption(OfflineConfig, "steps_apart", 1),
    *MEMORY_OPTIONS,
)


@with_options(STAGE, OFFLINE_OPTIONS)
def evaluate_offline_command(
    dataset: Annotated[
        str | None,
        typer.Argument(
            help="A dataset imported with --held-out N: a path to its .h5, its id, or the newest."
        ),
    ] = None,
    connectivity: ConnectivityRef = None,
    *,
    overrides: Overrides,
    common: Common,
) -> None:
    """Plan between two frames of each of some held-out episodes over the memory graph of the training
    frames, and judge the plans against the data: the share of their edges that are the data's own steps,
    how long they are against the episode's path and, where the data has states, whether each edge's change
    of state lies within the energy model's reach. Writes an `evaluation` and a PNG of the first plans."""
    session = common.session()
    data = session.resolve(dataset, "dataset")
    model = session.resolve(connectivity, "connectivity", data.domain)
    dev = common.device()
    graph_overrides = {k: v for k, v in overrides.items() if k not in ("n_tasks", "steps_apart")}
    settings = planning_settings(common, data.domain, graph_overrides, dev.type)
    given = {k: v for k, v in fields_of(OfflineConfig, overrides).items() if v is not None}
    from stages.evaluation.offline import evaluate_offline, plans_sheet

    outcome = evaluate_offline(
        session.store, Models(None, model, None, data), settings, OfflineConfig(**given), dev, common.force
    )
    session.emit(outcome, plans=str(plans_sheet(outcome.info)))
