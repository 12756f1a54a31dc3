"""The OpenFOAM participant's case-file table (``type = "openfoam"``), declared once with the
coupler's schema (coupler/schema.py); ``python -m coupler validate`` checks it, its mesh-motion
table included, before anything starts.

The window size is the run's (``[run] dt``): the generator writes the case with that deltaT,
and the participant takes one pimpleFoam step per window (checked against the case's deltaT
at the first window). The mesh motion is the participant's own ``mesh_motion`` table
(mesh_motion/settings.py), handed to the generator as its ``motion`` argument.
"""

from __future__ import annotations

import importlib
import inspect

from coupler.schema import ConfigError, Key, Table, Where
from mesh_motion import settings as motion

__all__ = ["ConfigError", "SCHEMA", "validate"]


def _generator_function(target: str, where: Where):
    mod, _, func = target.partition(":")
    try:
        return getattr(importlib.import_module(mod), func)
    except (ImportError, AttributeError, ValueError) as exc:
        raise where.err(f"generator {target!r} not found ({exc}); give 'package.module:function'") from None


def _generator(values: dict, where: Where) -> None:
    """The generator exists, and takes the mesh-motion table if one is given."""
    if not values["generator"]:
        if "mesh_motion" in values:
            raise where.at("mesh_motion").err("needs a generator that writes the case (key generator)")
        return
    fn = _generator_function(values["generator"], where.at("generator"))
    if "mesh_motion" in values and "motion" not in inspect.signature(fn).parameters:
        raise where.at("mesh_motion").err(
            f"generator {values['generator']!r} takes no mesh-motion table (it has no 'motion' parameter)")


SCHEMA = Table({
    "work_dir": Key(kind=str, doc="the OpenFOAM case folder, relative to the working directory"),
    "generator": Key("", doc="'module:function' writing the case: f(work_dir, dt, n_procs, moving, "
                             "[motion,] **generator_params)"),
    "generator_params": Key({}, table=Table(values=Key(None), fill=False, renamed={
        "motion": "the participant's table [participants.<name>.mesh_motion]"})),
    "mesh_motion": Key(None, table=motion.SCHEMA),
    "dt": Key(kind=float, unit="time", above=0.0, run="dt",
              doc="the window size the case is written for; a case file gives it once, as [run] dt"),
    "n_procs": Key(1, low=1),
    "two_d": Key(False, doc="one cell thick: forces per unit depth, no z displacement"),
    "moving": Key(True, doc="False: a static mesh (no dynamicMeshDict, nothing read)"),
    "address": Key("", doc="unix:/path or tcp:host:port (default: a socket in the case)"),
}, title="participant type 'openfoam'", rules=(_generator,))


def validate(table: dict, source: str = "<case>", key: str = "") -> dict:
    """The checked table (defaults filled in) or a ConfigError naming ``source`` and the key."""
    return SCHEMA.check(dict(table), Where(source, key))
