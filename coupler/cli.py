"""Command line: ``python -m coupler run CASE.toml`` (console script ``fsi-couple``).

    run CASE.toml [--output DIR] [--windows N] [--resume | --overwrite] [--no-history] [--quiet]
    validate CASE.toml          check the case file only (nothing is constructed or started)
    study STUDY.toml [--scenes N] [--list] [--no-plot]
                                run (or continue) a study: scenes of a case against a reference
    report RUN_DIR [--output PNG] [--slowest N] [--no-plot]
                                a run's summary and one-page PNG (coupler/report/)
    types                       list plugin types and participant types

``run`` holds the output directory for the run's length (coupler/run_dir.py: one run at a time,
an earlier run kept unless ``--overwrite``, continued with ``--resume``, coupler/resume.py) and
handles SIGINT and SIGTERM (coupler/interrupts.py). Exit codes: 0 done; 2 the case file or the
output directory (another run holds it, an earlier run without --resume or --overwrite, not
writable, nothing to resume); 3 the coupling failed (a participant died or failed, divergence,
max iterations); 4 an output file could not be written; 130 / 143 interrupted by SIGINT /
SIGTERM; 1 a bug (with its traceback). In a terminal ``run`` and ``study`` show a progress bar
(tqdm); with stdout a log or a pipe, or with ``--quiet``, ``run`` prints its per-window lines (or
none) as before.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from . import config as cfg
from . import plugins, resume
from .interrupts import Interrupts, PendingInterrupt, exit_code
from .observers import OutputError, ProgressBar, bar_width
from .participant import ParticipantError
from .run_dir import RunDir, RunDirError, check_writable, earlier_run
from .schemes.base import CouplingError

FAILURES = ((cfg.ConfigError, 2, "error"), (RunDirError, 2, "error"),
            (CouplingError, 3, "coupling failed"), (ParticipantError, 3, "coupling failed"),
            (OutputError, 4, "output failed"))


def parser() -> argparse.ArgumentParser:
    """The commands and their options (module docstring)."""
    ap = argparse.ArgumentParser(prog="fsi-couple", description="Partitioned FSI coupler")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a case")
    r.add_argument("case")
    r.add_argument("--output", help="output directory (overrides run.output_dir)")
    r.add_argument("--windows", type=int, help="run only up to window N")
    mode = r.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true",
                      help="continue the run in the output directory after its last write window")
    mode.add_argument("--overwrite", action="store_true", help="replace an earlier run in the output directory")
    r.add_argument("--no-history", action="store_true")
    r.add_argument("--quiet", action="store_true", help="no per-window progress lines")
    v = sub.add_parser("validate", help="validate a case file")
    v.add_argument("case")
    sub.add_parser("types", help="list available types")
    s = sub.add_parser("study", help="run (or continue) a study of a case file (docs/coupler.md, Studies)")
    s.add_argument("study")
    s.add_argument("--scenes", type=int, help="stop after the first N scenes (the reference runs first)")
    s.add_argument("--list", action="store_true", help="validate the study and list its scenes; run nothing")
    s.add_argument("--no-plot", action="store_true")
    rp = sub.add_parser("report", help="summary and one-page PNG of a run directory (docs/coupler.md, Run report)")
    rp.add_argument("run_dir")
    rp.add_argument("--output", help="the PNG (default RUN_DIR/report.png)")
    rp.add_argument("--slowest", type=int, default=5, help="how many of the slowest windows to list")
    rp.add_argument("--no-plot", action="store_true")
    return ap


def main(argv=None) -> int:
    """The command line; returns the exit code."""
    args = parser().parse_args(argv)
    if args.cmd == "study":
        return study(args)
    if args.cmd == "types":
        return types()
    if args.cmd == "validate":
        return validate(args)
    if args.cmd == "report":
        return report(args)
    return run(args)


def types() -> int:
    """``types``: every plugin type and participant type that resolves."""
    for kind in plugins.KINDS:
        print(f"{kind:13s} {', '.join(plugins.available(kind))}")
    print(f"{'participants':13s} {', '.join(sorted(plugins.participant_types()))}  (or 'package.module:Class')")
    return 0


def validate(args) -> int:
    """``validate CASE.toml``: the whole case file, and that its output directory can be
    written; says so when an earlier run is there (``run`` then needs --resume or --overwrite)."""
    try:
        case = cfg.load(args.case)
        out = Path(case.run.output_dir)
        check_writable(out)
    except (cfg.ConfigError, RunDirError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{case.path}: valid ({case.coupling.scheme}, {case.run.windows} windows of {case.run.dt:g} s, "
          f"participants {', '.join(case.coupling.order)})")
    if earlier_run(out):
        print(f"note: {out} holds an earlier run: `run` needs --resume (continue it) or --overwrite (replace it)")
    return 0


def run(args) -> int:
    """``run CASE.toml``: the case validated, the output directory taken (run_dir.py), the run
    built and executed; every way it can end mapped to its exit code and one message."""
    rd, rc, status = None, 1, "failed: unexpected error"
    with Interrupts() as interrupts:
        try:
            case = cfg.load(args.case)
            if args.windows:
                case.run.windows = min(case.run.windows, args.windows)
            mode = "resume" if args.resume else "overwrite" if args.overwrite else "new"
            rd = RunDir(Path(args.output or case.run.output_dir), mode, case=case.path)
            rd.open()
            print(execute(case, args, rd, interrupts), flush=True)
            rc, status = 0, "done"
        except KeyboardInterrupt as exc:
            rc, status = exit_code(exc), f"interrupted ({str(exc) or 'SIGINT'})"
            print(f"{status}: participants aborted, history kept up to the last accepted window"
                  + resume_hint(args, rd), file=sys.stderr)
        except tuple(f[0] for f in FAILURES) as exc:
            rc, what = next((code, what) for kind, code, what in FAILURES if isinstance(exc, kind))
            status = f"{what}: {exc}"
            print(status, file=sys.stderr)
        finally:
            if rd is not None:
                rd.close(status)
    return rc


def resume_hint(args, rd: RunDir | None) -> str:
    """How to continue an interrupted run, if it wrote a state to continue from."""
    if rd is None or not rd.lock.held or not rd.state_path.is_file():
        return ""
    output = f" --output {args.output}" if args.output else ""
    return f"; continue it with: python -m coupler run {args.case}{output} --resume"


def execute(case: cfg.CaseConfig, args, rd: RunDir, interrupts: Interrupts) -> str:
    """Build and run (resumed from the directory's state with ``--resume``); the summary line."""
    from .case import abort_all, build

    point = resume.load_point(rd.path) if args.resume else None
    if point is not None:
        print(f"resuming {rd.path} after window {point.index} (t = {point.t:g} s)", flush=True)
    n = case.run.windows
    bar = not args.quiet and terminal()
    lines = None if args.quiet or bar else (lambda line: print(f"[{line.split()[1]:>5s}/{n}] {line}", flush=True))
    t0 = time.perf_counter()
    run = build(case, progress=lines, output_dir=rd.path, history=False if args.no_history else None,
                resume=point, on_participant=interrupts.watch)
    try:
        add_observers(run, rd.path, point, bar)
        run.scheme.observers.insert(0, PendingInterrupt(interrupts))
        interrupts.raise_pending()
    except BaseException as exc:      # the participants are started: end them (case.py abort_all)
        abort_all(run.participants, f"set-up failed: {type(exc).__name__}: {exc}")
        raise
    run.execute()
    t = run.timing
    wall = time.perf_counter() - t0
    it = np.array(t.iterations)
    line = (f"done: {len(it)} windows" + (f" (windows {run.first_window}-{n}, resumed)" if point else "")
            + f", {it.sum()} iterations (mean {it.mean() if len(it) else 0:.2f}), wall {wall:.2f} s, "
            f"coupler {t.coupler:.3f} s, " + ", ".join(f"{p} {s:.2f} s" for p, s in t.participants.items()))
    if t.warnings:
        line += f"\n{len(t.warnings)} warning(s) recorded (windows accepted unconverged)"
    if run.history_path:
        line += f"\nhistory: {run.history_path}"
    return line


def terminal() -> bool:
    """Whether stdout is a terminal (the progress bar; a log or a pipe gets the lines)."""
    try:
        return sys.stdout.isatty()
    except (AttributeError, ValueError):
        return False


def add_observers(run, out_dir: Path, point, bar: bool) -> None:
    """What the command line adds to a built run: the interface series (coupler/interface_output.py,
    before the state writer: a resumed run finds its steps up to the state) and, in a terminal,
    the progress bar (coupler/observers.py ``ProgressBar``) unless ``[run] progress = false``."""
    from .interface_output import InterfaceOutput

    obs = run.scheme.observers
    obs.insert(len(obs) - 1, InterfaceOutput.for_run(run, out_dir, None if point is None else point.t))
    if bar and run.case.run.progress:
        obs.append(ProgressBar(run.case.run.windows, run.first_window, file=sys.stdout))


def report(args) -> int:
    """``report RUN_DIR``: print the run's summary and write its PNG (coupler/report/)."""
    from .report import figure, format_summary, load, summarize
    from .report.data import ReportError

    try:
        data = load(args.run_dir)
    except ReportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    summary = summarize(data, args.slowest)
    print(format_summary(summary, args.run_dir))
    if not args.no_plot:
        print(f"report: {figure(data, summary, args.output or Path(args.run_dir) / 'report.png')}")
    return 0


def study(args) -> int:
    """``study STUDY.toml``: the whole study is validated before anything runs."""
    from . import study as studies

    try:
        with Interrupts():
            return run_study(studies, args)
    except cfg.ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(f"interrupted ({str(exc) or 'SIGINT'}): finished scenes keep their marker; run the same command "
              "again to continue", file=sys.stderr)
        return exit_code(exc)


def run_study(studies, args) -> int:
    """List or run the study (SIGTERM, like SIGINT, stops it after the scene's abort)."""
    st = studies.load(args.study)
    if args.list:
        for tag, sc in [("ref", st.reference)] + [(str(i), sc) for i, sc in enumerate(st.scenes, 1)]:
            shared = f" (the same case as {sc.same_as!r})" if sc.same_as else ""
            print(f"[{tag}] {sc.label}: {sc.dir}{shared}")
        print(f"{st.path}: valid ({len(st.scenes)} scenes and the reference, combine {st.combine})")
        return 0
    total = 1 + (len(st.scenes) if args.scenes is None else min(args.scenes, len(st.scenes)))
    echo, bar = study_echo(total)
    try:
        studies.run(st, limit=args.scenes, plot=not args.no_plot, echo=echo)
    finally:
        if bar is not None:
            bar.close()
    return 0


def study_echo(total: int):
    """(echo, bar) for a study: in a terminal, a tqdm bar over the scenes (the reference
    counted), each scene's line printed above it; else the lines alone (bar None)."""
    if not terminal():
        return (lambda line: print(line, flush=True)), None
    from tqdm import tqdm

    bar = tqdm(total=total, unit="scene", file=sys.stdout, leave=True, **bar_width(sys.stdout),
               bar_format="{percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} scenes [{elapsed}<{remaining}, "
                          "{rate_inv_fmt}]")

    def echo(line: str) -> None:
        bar.write(line, file=sys.stdout)
        if line.startswith("["):     # a scene's row (execute.py: "[ref]", "[i/n]")
            bar.update(1)
    return echo, bar


if __name__ == "__main__":
    sys.exit(main())
