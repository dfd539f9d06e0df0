"""The `htm` application: commands registered from their modules, errors turned into one line."""

from __future__ import annotations

import errno
import os
import sys
from collections.abc import Callable

import typer

from artifacts.errors import HtmError
from htmcli import (
    data,
    doctor,
    evaluation,
    inspect,
    interchange,
    maintenance,
    offline,
    planning,
    results,
    sweep,
    train,
)
from stages.core.runner import is_disk_full
from stages.training.stop import Stopped

app = typer.Typer(
    name="htm",
    help="Zero-shot visual planning with Hallucinative Topological Memory. Every stage reads and writes "
    "versioned HDF5 artifacts in a store, cached by the hash of its inputs and parameters.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

COMMANDS: dict[str, Callable[..., None]] = {
    "collect": data.collect_command,
    "train-cvae": train.train_cvae_command,
    "train-cpc": train.train_cpc_command,
    "train-inverse": train.train_inverse_command,
    "train-classifier": train.train_classifier_command,
    "train-video": train.train_video_command,
    "hallucinate": planning.hallucinate_command,
    "build-graph": planning.build_graph_command,
    "plan": planning.plan_command,
    "execute": planning.execute_command,
    "task": data.task_command,
    "import": interchange.import_command,
    "export": interchange.export_command,
    "evaluate": evaluation.evaluate_command,
    "evaluate-offline": offline.evaluate_offline_command,
    "run": evaluation.run_command,
    "report": evaluation.report_command,
    "results": results.results_command,
    "sweep": sweep.sweep_command,
    "ls": inspect.ls_command,
    "show": inspect.show_command,
    "verify": maintenance.verify_command,
    "gc": maintenance.gc_command,
    "rm": maintenance.rm_command,
    "doctor": doctor.doctor_command,
}
for name, function in COMMANDS.items():
    app.command(name)(function)
app.callback()(doctor.root_options)


def main() -> None:
    """Console entry point: a failure prints one line and exits 1 (a traceback only with HTM_DEBUG=1)."""
    debug = os.environ.get("HTM_DEBUG") == "1"
    try:
        app()
    except Stopped as exc:
        print(f"htm: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)
    except HtmError as exc:
        if debug:
            raise
        print(f"htm: error: {exc}", file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt:
        print("htm: interrupted; partial work is kept and the next run resumes it", file=sys.stderr)
        sys.exit(130)
    except Exception as exc:  # noqa: BLE001
        if debug:
            raise
        print(f"htm: error: {unexpected_error_line(exc)}", file=sys.stderr)
        sys.exit(1)


def unexpected_error_line(exc: Exception) -> str:
    if isinstance(exc, OSError) and is_disk_full(exc):
        where = f" writing {exc.filename}" if exc.filename else ""
        return f"the disk is full{where}; free space and run the command again"
    if isinstance(exc, OSError) and exc.errno == errno.EROFS:
        return (
            f"{exc.filename or 'the store'} is on a read-only file system, and this command must write to "
            "the store; pass --store DIR on a writable disk (ls, show, verify and fully cached stages work "
            "as they are)"
        )
    return f"{type(exc).__name__}: {exc} (rerun with HTM_DEBUG=1 for the traceback)"
