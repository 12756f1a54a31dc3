"""Command line: ``python -m coupler run CASE.toml`` (console script ``fsi-couple``).

    run CASE.toml [--output DIR] [--windows N] [--no-history] [--quiet]
    validate CASE.toml          check the case file only (nothing is constructed or started)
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
    args = ap.parse_args(argv)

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


if __name__ == "__main__":
    sys.exit(main())
