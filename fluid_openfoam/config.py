"""The OpenFOAM participant's case-file table (``type = "openfoam"``), declared once with the
coupler's schema (coupler/schema.py); ``python -m coupler validate`` checks it, its mesh-motion
table included, before anything starts.

The window size is the run's (``[run] dt``): the generator writes the case with that deltaT,
and the participant takes one pimpleFoam step per window (checked against the case's deltaT
at the first window). The mesh motion is the participant's own ``mesh_motion`` table
(mesh_motion/settings.py), handed to the generator as its ``motion`` argument.

Checked here, before anything is generated or deleted (fluid_openfoam/case_checks.py): the
generator's parameters against its signature, the link's address (socket path length; TCP only
on a named interface, loopback unless ``allow_remote``), that work_dir can be written, and for
a case without a generator the coupled and monitor patches against its mesh.
"""

from __future__ import annotations

import importlib
import inspect

from coupler.schema import ConfigError, Key, Table, Where
from mesh_motion import settings as motion

from . import case_checks
from . import solver_settings as solvers

__all__ = ["ConfigError", "SCHEMA", "validate", "generator_function", "generator_arguments"]


def generator_function(target: str):
    """The function named by 'package.module:function'."""
    mod, _, func = target.partition(":")
    return getattr(importlib.import_module(mod), func)


def _generator_function(target: str, where: Where):
    try:
        return generator_function(target)
    except (ImportError, AttributeError, ValueError) as exc:
        raise where.err(f"generator {target!r} not found ({exc}); give 'package.module:function'") from None


def generator_arguments(p: dict) -> dict:
    """The generator's keyword arguments from the checked table: its generator_params, the
    run's dt, n_procs, moving, and the mesh-motion, solver and PIMPLE tables when given."""
    args = dict(p["generator_params"], dt=p["dt"], n_procs=p["n_procs"], moving=p["moving"])
    if p.get("mesh_motion") is not None:
        args["motion"] = p["mesh_motion"]
    if p["solvers"]:
        args["solvers"] = p["solvers"]
    args.update(solvers.pimple_arguments(p["pimple"]))
    return args


def _generator(values: dict, where: Where) -> None:
    """The generator exists, and takes the mesh-motion table and the solver settings if given."""
    given = [k for k in ("mesh_motion", "solvers", "pimple") if values.get(k)]
    if not values["generator"]:
        if given:
            raise where.at(given[0]).err("needs a generator that writes the case (key generator)")
        return
    fn = _generator_function(values["generator"], where.at("generator"))
    params = inspect.signature(fn).parameters
    if "mesh_motion" in given and "motion" not in params:
        raise where.at("mesh_motion").err(
            f"generator {values['generator']!r} takes no mesh-motion table (it has no 'motion' parameter)")
    if any(k in given for k in ("solvers", "pimple")) and \
            not any(q.kind is inspect.Parameter.VAR_KEYWORD for q in params.values()):
        raise where.at(given[-1]).err(f"generator {values['generator']!r} does not pass settings on to "
                                      "FluidCase (it takes no **kw)")
    case_checks.generator_params(values["generator"], params, values["generator_params"],
                                 where.at("generator_params"))


def _static_mesh(values: dict, where: Where) -> None:
    """No motion-solver settings for a mesh that does not move."""
    for f in values.get("solvers") or {}:
        if f.startswith("cellDisplacement") and not values["moving"]:
            raise where.at("solvers").at(f).err("the mesh does not move (moving = false)")


# generator_params keys that have their own table (one way to give each setting)
OWN_TABLES = {"motion": "the participant's table [participants.<name>.mesh_motion]",
              "solvers": "the participant's table [participants.<name>.solvers]",
              "p_solver": "participants.<name>.solvers.p.solver",
              "p_tolerance": "participants.<name>.solvers.p.tolerance",
              "u_tolerance": "participants.<name>.solvers.U.tolerance",
              "motion_tolerance": "participants.<name>.solvers.cellDisplacement.tolerance",
              **{field: f"participants.<name>.pimple.{key}" for key, field in solvers.PIMPLE_FIELDS.items()}}


SCHEMA = Table({
    "work_dir": Key(kind=str, doc="the OpenFOAM case folder, relative to the working directory"),
    "generator": Key("", doc="'module:function' writing the case: f(work_dir, dt, n_procs, moving, "
                             "[motion,] **generator_params)"),
    "generator_params": Key({}, table=Table(values=Key(None), fill=False, renamed=OWN_TABLES)),
    "mesh_motion": Key(None, table=motion.SCHEMA),
    "solvers": Key({}, table=solvers.SOLVERS, doc="linear solvers per field (fluid_openfoam/solver_settings.py)"),
    "pimple": Key({}, table=solvers.PIMPLE, doc="PIMPLE correctors and consistent"),
    "dt": Key(kind=float, unit="time", above=0.0, run="dt",
              doc="the window size the case is written for; a case file gives it once, as [run] dt"),
    "n_procs": Key(1, low=1),
    "two_d": Key(False, doc="one cell thick: forces per unit depth, no z displacement"),
    "moving": Key(True, doc="False: a static mesh (no dynamicMeshDict, nothing read)"),
    "address": Key("", doc="unix:/path or tcp:host:port (default: a socket in a private directory of the run)"),
    "allow_remote": Key(False, doc="a TCP address other than loopback (0.0.0.0, an external interface) is meant"),
}, title="participant type 'openfoam'",
   rules=(_generator, _static_mesh, case_checks.address, case_checks.work_dir, case_checks.mesh_patches))


def validate(table: dict, source: str = "<case>", key: str = "") -> dict:
    """The checked table (defaults filled in) or a ConfigError naming ``source`` and the key."""
    return SCHEMA.check(dict(table), Where(source, key))
