"""What one run of the 3-D valve bench does: its options (mesh level, fluid pair, root, control
points, pressure curve, diastole, contact, saved state), the pressure curve they select, and
the check that a saved state fits the options it is resumed with."""

from __future__ import annotations

import argparse
import json
from functools import partial

import numpy as np

from . import params as P

# option values renamed for what they are; an old value is an error that names the new one
RENAMED = {"level": {"seed": "paper_size"}, "pressure": {"seed": "three_lobe", "seed_rc": "three_lobe_fitted"}}
SAVED_KEYS = ("level", "root", "per_side", "pair", "pressure", "steps", "contact")


def _renamed(option: str):
    def value(v: str) -> str:
        if v in RENAMED[option]:
            raise argparse.ArgumentTypeError(f"{v!r} is now called {RENAMED[option][v]!r}")
        return v
    return value


def parser(doc: str) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--level", default="paper_size", type=_renamed("level"), choices=sorted(P.LEVELS),
                    help="mesh level (params.LEVELS): paper_size (about the seed's 20k fluid dofs) or fine")
    ap.add_argument("--steps", type=int, default=P.STEPS)
    ap.add_argument("--per-side", type=int, default=2,
                    help="control points per face edge (2: 2 x 2 per face; 1 leaks, docs/valve.md)")
    ap.add_argument("--max-halvings", type=int, default=3,
                    help="step halvings tried when Newton fails (0: stop at the first failure)")
    ap.add_argument("--pair", default="taylor_hood", choices=("taylor_hood", "crouzeix_raviart"))
    ap.add_argument("--pressure", default="three_lobe_fitted", type=_renamed("pressure"), choices=sorted(P.PRESSURES),
                    help="p_lv - p_ao curve (params.py): the sine stand-in, the three-lobe one built from the "
                         "seed's stated times (three_lobe) or the three-lobe one recalibrated for the valve's "
                         "resistance (three_lobe_fitted, default)")
    ap.add_argument("--root", default="sinus", choices=P.ROOTS,
                    help="fluid root: the Table 1 sinus bulge (params.py) or the straight cylinder")
    ap.add_argument("--diastole-steps", type=int, default=40,
                    help="at most this many steps after systole with dp held at its end-systolic "
                         "value, stopped when the orifice area stops falling (0: systole only)")
    ap.add_argument("--no-settle", action="store_true",
                    help="run all --diastole-steps (do not stop when the orifice area and the "
                         "backflow have settled)")
    ap.add_argument("--dp-close", type=float, default=P.DP_CLOSE,
                    help="closing ramp's end value [Pa] of the three-lobe curves (held in "
                         "diastole); it acts only after T_REV = 0.185 s")
    ap.add_argument("--contact", type=float, default=0.0, metavar="KAPPA",
                    help="leaflet-leaflet contact (with the contact and symmetry planes) by a "
                         "penalty KAPPA [Pa/m], e.g. 1e9 (0: none, as in the seed)")
    ap.add_argument("--newton-max-it", type=int, default=25)
    ap.add_argument("--save-state", default="",
                    help="write the state after step --save-step (npz) for --resume")
    ap.add_argument("--save-step", type=int, default=0,
                    help="step after which --save-state writes (default: the last systole step)")
    ap.add_argument("--resume", default="",
                    help="start from a --save-state file (same level, root, per-side, pair, "
                         "pressure, and --dp-close unless it was saved before T_REV; its rows "
                         "are reused) and run on from the step after it")
    ap.add_argument("--tag", default="",
                    help="writes valve3d_<tag>.json/.png instead of valve3d.json/.png")
    return ap


def pressure_curve(args):
    """p_lv - p_ao(t) of ``--pressure``, with ``--dp-close`` for the three-lobe curves."""
    if args.pressure == "sine" and args.dp_close != P.DP_CLOSE:
        raise SystemExit("--dp-close: the sine curve has no closing ramp")
    dpf = P.PRESSURES[args.pressure]
    return dpf if args.pressure == "sine" else partial(dpf, dp_close=args.dp_close)


def state_meta(args, rows: list[dict]) -> str:
    """What a saved state records besides the arrays: the options it was made with and its rows."""
    return json.dumps(dict(level=args.level, root=args.root, per_side=args.per_side, pair=args.pair,
                           pressure=args.pressure, dp_close=args.dp_close, contact=args.contact,
                           steps=args.steps, rows=rows))


def resumed_rows(args, system) -> list[dict]:
    """The rows of the ``--resume`` file, with ``system`` restored to its state; an error when
    the file was made with other options (values saved under an old name count as the new)."""
    st = np.load(args.resume, allow_pickle=False)
    meta = json.loads(str(st["meta"]))
    for k in SAVED_KEYS:
        saved = meta.get(k, 0.0 if k == "contact" else None)
        saved = RENAMED.get(k, {}).get(saved, saved)
        if saved != getattr(args, k):
            raise SystemExit(f"--resume: {k} is {saved!r} in {args.resume}")
    rows = meta["rows"]
    saved_close = meta.get("dp_close", P.DP_CLOSE)
    if saved_close != args.dp_close and rows[-1]["time"] > P.T_REV:
        raise SystemExit(f"--resume: dp_close is {saved_close} in {args.resume}, saved after "
                         f"T_REV = {P.T_REV} s, where the closing ramp already acted")
    system.restore([st[k] for k in system.STATE])
    return rows
