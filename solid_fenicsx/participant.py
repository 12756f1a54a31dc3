"""The FEniCSx layered wall as a coupling participant (coupler/participant.py contract).

Reads interface forces (``load = "force"``: nodal and conservative, one force per wet vertex
added straight to the right-hand side at its vertex dof) or tractions (``load = "traction"``:
per-vertex values interpolated into the P1 boundary traction function); writes the
displacements of the wet vertices. Points are the wet-boundary vertices, ordered by their input
(mesh-file) node index, the same on any number of ranks (see interface.py).

MPI: every rank runs the same calls (SPMD). Inputs are taken from rank 0's arrays; outputs and
the interface mesh are returned on every rank, identical.

A linear wall factorises its operator once and reuses the factors for every iteration and
window (only the right-hand side changes; the solver's own business, see solver.py); the time
integration is Newmark / generalised-alpha (seed 001, Eqs. 22-24).

Restart (issue 17): when the runner gives a run directory (``run_dir``), every write window's
``accept`` writes the solver state to ``<run_dir>/restart/<name>/<index>.npz`` (restart.py);
``resume_at(t, index)`` before ``start()`` makes ``start()`` continue from that file.
"""

from __future__ import annotations

import time
from pathlib import Path

from .mpi import MPI

import numpy as np

from coupler.participant import InterfaceMesh, Needs, Participant, ParticipantError, Window
from coupler.resume import restart_file

from . import config as wall_config
from . import restart
from .interface import VertexInterface
from .meshes import WallMesh, gmsh_file_mesh, rectangle_mesh, ring_mesh
from .solver import WallSolver


def build_mesh(mesh_cfg: dict, comm=MPI.COMM_WORLD) -> WallMesh:
    kw = {k: v for k, v in mesh_cfg.items() if k != "kind"}
    kind = mesh_cfg["kind"]
    if kind == "ring":
        return ring_mesh(comm=comm, **kw)
    if kind == "rectangle":
        return rectangle_mesh(comm=comm, **kw)
    return gmsh_file_mesh(kw["file"], int(kw.get("gdim", 3)), comm=comm)


class FenicsxWallParticipant(Participant):
    """Solid participant. Build it from a case-file table (:meth:`from_config`) or from a
    ready :class:`WallSolver` (``solver=``, ``wet=``)."""

    SCHEMA = wall_config.SCHEMA   # the case-file table (solid_fenicsx/config.py)

    def __init__(self, *, solver: WallSolver | None = None, config: dict | None = None,
                 wet: int | None = None, load: str = "force", name: str = "solid",
                 mesh_name: str = "solid_wet", read_data: str | None = None,
                 write_data: str = "Displacement", output: dict | None = None,
                 source: str = "<case>", key: str = ""):
        super().__init__()
        if (solver is None) == (config is None):
            raise ValueError("give exactly one of solver= or config=")
        self._config = wall_config.validate(config, source, key) if config is not None else None
        if self._config is not None:
            wall_config.check_mesh_file(self._config, source, key)
        c = self._config or {}
        self.name = c.get("name", name)
        self.load = c.get("load", load)
        self.mesh_name = c.get("mesh_name", mesh_name)
        rd = c.get("read_data", read_data or ("Force" if self.load == "force" else "Traction"))
        wd = c.get("write_data", write_data)
        self.reads = {rd: self.mesh_name}
        self.writes = {wd: self.mesh_name}
        self._read, self._write = rd, wd
        self.wet = c.get("wet", wet)
        if self.wet is None:
            raise ValueError("wet facet tag missing")
        self.output_cfg = c.get("output", output)
        # degree > 1: spread vertex forces as the conservative P1 traction (see solve)
        self._smooth_forces = bool(c["force_spread"]) and c["degree"] > 1 if solver is None else False
        self.solver = solver
        self.needs = Needs(checkpoint=True)
        self.iface = None
        self.writer = None
        self._state = None
        self._where = (source, key)   # for errors found when the mesh is built
        self._resume: tuple[float, int] | None = None

    @classmethod
    def from_config(cls, name, params: dict | None = None, case_dir=None, *,
                    source: str | None = None) -> "FenicsxWallParticipant":
        """Build from a case-file table, nothing started. The coupler's case runner calls
        ``from_config(name, params, case_dir)`` with the checked table, the run's ``dt``
        included (coupler/participant.py); ``from_config(table)`` also works, ``dt`` in the
        table. Relative ``mesh.file`` and ``output.dir`` are taken from ``case_dir``.
        ``n_procs`` > 1: a :class:`solid_fenicsx.ranks.WallOnRanks` running this wall on that
        many ranks of its own (the coupler sees the same contract)."""
        if isinstance(name, dict):
            config, name = dict(name), None
        else:
            config = dict(params or {})
            config.setdefault("name", str(name))
        config.pop("type", None)
        if case_dir is not None:
            base = Path(case_dir)
            if isinstance(config.get("mesh"), dict) and "file" in config["mesh"]:
                config["mesh"] = dict(config["mesh"], file=str(base / config["mesh"]["file"]))
            if isinstance(config.get("output"), dict) and "dir" in config["output"]:
                config["output"] = dict(config["output"], dir=str(base / config["output"]["dir"]))
        obj = cls(config=config, source=source or str(case_dir or "<case>"),
                  key=f"participants.{name}" if name is not None else "")
        obj.case_dir = case_dir
        if obj._config["n_procs"] > 1:          # the wall on its own ranks, driven from here
            from .ranks import WallOnRanks
            return WallOnRanks(obj, obj._config["n_procs"])
        return obj

    def initial_data(self):
        """Zero displacements before the first solve (after :meth:`start`)."""
        if self.iface is None:
            return {}
        return {self._write: np.zeros((self.iface.size, 3))}

    def _build_solver(self) -> WallSolver:
        c = self._config
        wall = build_mesh(c["mesh"])
        newton = c["newton"]
        t = dict(c["time"])
        scheme = {"kind": t.pop("scheme"), **t}
        spread = self.load == "traction" or self._smooth_forces
        return WallSolver(
            wall, wall_config.materials(c["materials"]), model=c["model"], degree=c["degree"],
            scheme=scheme, dt=c["dt"], clamp=c["clamp"], fix=wall_config.fixed(c["fix"]),
            traction_tags=wall_config.wet_tags(c["wet"]) if spread else [],
            gravity=c.get("gravity"), newton_rtol=newton["rtol"], newton_atol=newton["atol"],
            newton_max_it=newton["max_it"], warm_start=newton["warm_start"])

    def _check_built_mesh(self) -> None:
        """The table's tags against the built mesh (validate checks them before, where the
        mesh is known without building it: mesh_tags.py)."""
        wall, comm = self.solver.wall, self.solver.comm
        facets = set().union(*comm.allgather(set(np.unique(wall.facet_tags.values).tolist())))
        cells = set().union(*comm.allgather(set(np.unique(wall.cell_tags.values).tolist())))
        wall_config.check_built(self._config, facets, cells, self.solver.gdim, *self._where)

    # -- contract -----------------------------------------------------------------------------
    def resume_at(self, t: float, index: int) -> None:
        """Continue after window ``index`` (ended at ``t``): :meth:`start` loads its restart
        file. Called before start(); the file must be there."""
        if self.run_dir is None:
            raise ParticipantError(f"{self.name}: cannot resume without a run directory (run_dir)")
        path = restart_file(self, index)
        if not path.is_file():
            raise ParticipantError(f"{self.name}: no restart file for window {index}: {path}")
        self._resume = (float(t), int(index))

    def start(self) -> dict[str, InterfaceMesh]:
        t0 = time.perf_counter()
        if self.solver is None:
            self.solver = self._build_solver()
            self._check_built_mesh()
        self.iface = VertexInterface(self.solver, self.wet)
        if self._resume is not None:
            t, index = self._resume
            restart.load(self.solver, restart_file(self, index), t, index)
        if self.output_cfg:
            self.writer = self._output()
        self.timings["start"] = time.perf_counter() - t0
        return {self.mesh_name: InterfaceMesh(self.mesh_name, self.iface.points)}

    def _output(self):
        """VTX writers in ``output.dir``; a resumed run writes into ``resumed_at_<index>/``
        there (a VTX file cannot be appended to: the earlier run's files stay as they are)."""
        from .output import WallOutput
        o = self.output_cfg
        directory = Path(o["dir"])
        if self._resume is not None:
            directory = directory / f"resumed_at_{self._resume[1]:06d}"
        return WallOutput(self.solver, directory, stress=o.get("stress", True), axis=o.get("axis"))

    def solve(self, window: Window, inputs):
        t0 = time.perf_counter()
        s = self.solver
        s.set_dt(window.dt)
        data = inputs.get(self._read) if inputs is not None else None
        if data is None and s.comm.rank == 0:
            raise KeyError(f"{self.name}: input {self._read!r} missing")
        if self.load == "force" and self._smooth_forces:
            # quadratic elements: vertex forces only on vertex dofs would be a spiky load
            # (it wrecked the 3-D tube); spread them as the conservative P1 traction instead
            self.iface.apply_tractions(self.iface.forces_to_tractions(data))
        elif self.load == "force":
            self.iface.apply_forces(data)
        else:
            self.iface.apply_tractions(data)
        s.solve()
        out = {self._write: self.iface.gather(s.u)}
        self.timings["solve"] = self.timings.get("solve", 0.0) + time.perf_counter() - t0
        return out

    def save_state(self) -> None:
        self._state = self.solver.get_state()

    def restore_state(self) -> None:
        if self._state is None:
            raise RuntimeError(f"{self.name}: restore_state() before save_state()")
        self.solver.set_state(self._state)

    def accept(self, window: Window) -> None:
        self.solver.accept()
        if not window.write:
            return
        if self.writer is not None:
            self.writer.write(window.t_end)
        if self.run_dir is not None:
            restart.write(self.solver, restart_file(self, window.index), window.t_end, window.index)

    def finish(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None
