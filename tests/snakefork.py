"""Many Snakemake CLI runs from one interpreter (``wfcopy.snakemake_many``): Snakemake and the
package are imported once, then each run is a forked child that calls ``snakemake.cli.main``
with its arguments in its working directory, as ``python -m snakemake ARGS`` would, and exits
with its exit code; its standard output and error go to a file (``out``). A run of ``python -m snakemake``
spends ~1.4 s of its ~2.1 s importing; a forked child starts from the imported state.

Reads one JSON list from standard input: ``[{"wd": ..., "args": [...], "out": ...}, ...]`` and
the number of runs at a time as ``argv[1]``; writes one exit code per run, in order, as a JSON
list to standard output.

``--serve`` (``wfcopy.snakemake``): a server for one test process, one run at a time. Reads one
JSON request per line, ``{"wd", "args", "out", "err", "env", "timeout"}``: the forked child runs
in ``wd`` with exactly the environment ``env``, its standard output and error going to the files
``out`` and ``err``, in a process group of its own (a run past ``timeout`` s is killed with its
jobs); answers one JSON line ``{"code": exit code, "timed_out": bool}``.
"""
from __future__ import annotations

import contextlib
import json
import os
import signal
import sys
import time

import snakemake.cli

import granular_wsl.pipeline.config  # noqa: F401 (the Snakefile's first import)


def _child(run: dict) -> None:
    """In a forked child: the run as ``python -m snakemake ARGS`` in ``wd``, in a process group of
    its own, standard output to the file ``out`` and standard error to ``err`` (default: ``out``),
    with exactly the environment ``env`` if given; then ``os._exit`` with its code (never returns)."""
    code = 1
    try:
        os.setpgid(0, 0)
        os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
        out = os.open(run["out"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        err = os.open(run["err"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644) if "err" in run else out
        os.dup2(out, 1)
        os.dup2(err, 2)
        os.chdir(run["wd"])
        if "env" in run:
            os.environ.clear()
            os.environ.update(run["env"])
        sys.path[0] = run["wd"]  # as ``python -m`` puts the working directory first
        sys.argv = ["snakemake", *run["args"]]
        snakemake.cli.main(run["args"])
        code = 0
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    except BaseException as e:  # noqa: BLE001 (reported in the run's error output, exit 1)
        print(f"snakefork: {type(e).__name__}: {e}", file=sys.stderr)
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def _collect_plugins() -> None:
    """Import the installed Snakemake plugins once (the registries the CLI builds on every start:
    ~0.4 s, the SLURM plugin's ``scontrol show config`` included), so that the children share them."""
    from snakemake_interface_executor_plugins.registry import ExecutorPluginRegistry
    from snakemake_interface_logger_plugins.registry import LoggerPluginRegistry
    from snakemake_interface_report_plugins.registry import ReportPluginRegistry
    from snakemake_interface_scheduler_plugins.registry import SchedulerPluginRegistry
    from snakemake_interface_storage_plugins.registry import StoragePluginRegistry

    for registry in (ExecutorPluginRegistry, StoragePluginRegistry, ReportPluginRegistry, LoggerPluginRegistry,
                     SchedulerPluginRegistry):
        registry()


def serve() -> None:
    """``--serve``: one request per line of standard input, one answer per line of standard output."""
    _collect_plugins()
    for line in sys.stdin:
        req = json.loads(line)
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:
            _child(req)
        deadline = time.monotonic() + float(req["timeout"])
        timed_out = False
        try:
            while True:
                done, status = os.waitpid(pid, os.WNOHANG)
                if done:
                    break
                if time.monotonic() > deadline and not timed_out:
                    timed_out = True
                    with contextlib.suppress(ProcessLookupError):
                        os.killpg(pid, signal.SIGKILL)
                time.sleep(0.02)
        except BaseException:  # interrupted (the session ends): the run and its jobs go too
            with contextlib.suppress(ProcessLookupError):
                os.killpg(pid, signal.SIGKILL)
            raise
        sys.stdout.write(json.dumps({"code": os.waitstatus_to_exitcode(status), "timed_out": timed_out}) + "\n")
        sys.stdout.flush()


def main() -> None:
    _collect_plugins()
    runs = json.load(sys.stdin)
    width = max(1, int(sys.argv[1]))
    codes: list[int | None] = [None] * len(runs)
    running: dict[int, int] = {}  # pid -> index
    for i, run in enumerate(runs):
        while len(running) >= width:
            pid, status = os.wait()
            codes[running.pop(pid)] = os.waitstatus_to_exitcode(status)
        pid = os.fork()
        if pid == 0:
            _child(run)
        running[pid] = i
    while running:
        pid, status = os.wait()
        codes[running.pop(pid)] = os.waitstatus_to_exitcode(status)
    json.dump(codes, sys.stdout)


if __name__ == "__main__":
    serve() if sys.argv[1:] == ["--serve"] else main()
