"""`htm results`: the results page's tables, written from a store's evaluations."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from artifacts.errors import HtmError
from htmcli.fields import Common, with_options


@with_options(("store", "json_out", "quiet"))
def results_command(
    template: Annotated[
        Path,
        typer.Option(help="The page's prose, with a line <!-- htm:table DOMAIN --> where each table goes."),
    ],
    out: Annotated[Path, typer.Option(help="The page to write (a Markdown file).")],
    *,
    common: Common,
) -> None:
    """Write the results page: the template's prose with each domain's table of methods (success,
    feasibility and seconds per plan, means over seeds with 95% intervals, success per seed, the paper's)
    from the newest evaluation of each seed in the store, each table naming its evaluations, their machine
    and commit. Reads `evaluation` artifacts; writes --out."""
    session = common.session()
    if not template.is_file():
        raise HtmError(f"template {template} does not exist; pass the page's prose with its table markers")
    from stages.evaluation.results_page import results_page

    page = results_page(template.read_text(), session.store)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page)
    lines = page.count("\n")
    session.emit_data({"page": str(out.resolve()), "lines": lines}, str(out.resolve()))
