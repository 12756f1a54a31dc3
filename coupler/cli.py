"""Command line: ``python -m coupler run CASE.toml`` (console script ``fsi-couple``).

    run CASE.toml [--output DIR] [--windows N] [--no-history] [--quiet]
    validate CASE.toml          check the case file only (nothing is constructed or started)
    study STUDY.toml [--scenes N] [--list] [--no-plot]
                                run (or continue) a study: scenes of a case against a reference
    types                       list plugin types and participant types
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from . import config as cfg
from . import plugins
from .participant import ParticipantError
from .schemes.base import CouplingError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="fsi-couple", description="Partitioned FSI coupler")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a case")
    r.add_argument("case")
    r.add_argument("--output", help="output directory (overrides run.output_dir)")
    r.add_argument("--windows", type=int, help="run only the first N windows")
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
    args = ap.parse_args(argv)
    if args.cmd == "study":
        return study(args)

    if args.cmd == "types":
        for kind in plugins.KINDS:
            print(f"{kind:13s} {', '.join(plugins.available(kind))}")
        print(f"{'participants':13s} {', '.join(sorted(plugins.participant_types()))}  (or 'package.module:Class')")
        return 0
    try:
        case = cfg.load(args.case)
    except cfg.ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.cmd == "validate":
        print(f"{case.path}: valid ({case.coupling.scheme}, {case.run.windows} windows of {case.run.dt:g} s, "
              f"participants {', '.join(case.coupling.order)})")
        return 0
    if args.windows:
        case.run.windows = min(case.run.windows, args.windows)
    from .case import build

    n = case.run.windows
    progress = None if args.quiet else (lambda line: print(f"[{line.split()[1]:>5s}/{n}] {line}", flush=True))
    t0 = time.perf_counter()
    try:
        run = build(case, progress=progress, output_dir=args.output, history=False if args.no_history else None)
        run.execute()
    except cfg.ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (CouplingError, ParticipantError) as exc:
        print(f"coupling failed: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("interrupted: participants aborted, history kept up to the last accepted window", file=sys.stderr)
        return 130
    t = run.timing
    wall = time.perf_counter() - t0
    it = np.array(t.iterations)
    print(f"done: {len(it)} windows, {it.sum()} iterations (mean {it.mean():.2f}), wall {wall:.2f} s, "
          f"coupler {t.coupler:.3f} s, " + ", ".join(f"{p} {s:.2f} s" for p, s in t.participants.items()))
    if t.warnings:
        print(f"{len(t.warnings)} warning(s) recorded (windows accepted unconverged)")
    if run.history_path:
        print(f"history: {run.history_path}")
    return 0


def study(args) -> int:
    """``study STUDY.toml``: the whole study is validated before anything runs."""
    from . import study as studies

    try:
        st = studies.load(args.study)
        if args.list:
            for tag, sc in [("ref", st.reference)] + [(str(i), sc) for i, sc in enumerate(st.scenes, 1)]:
                shared = f" (the same case as {sc.same_as!r})" if sc.same_as else ""
                print(f"[{tag}] {sc.label}: {sc.dir}{shared}")
            print(f"{st.path}: valid ({len(st.scenes)} scenes and the reference, combine {st.combine})")
            return 0
        studies.run(st, limit=args.scenes, plot=not args.no_plot, echo=lambda line: print(line, flush=True))
    except cfg.ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: finished scenes keep their marker; run the same command again to continue",
              file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
