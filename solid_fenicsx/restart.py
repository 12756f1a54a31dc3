"""Restart files of the wall: everything a window depends on, written at every write window,
read back so that a resumed run continues bit-identically (issue 17 item 1).

What a window needs (``WallSolver.get_state``): the accepted displacement, velocity and
acceleration d_n, v_n, a_n (Newmark / generalised-alpha, seed 001 Eqs. 22-23), and the loads of
the accepted window, which generalised-alpha weighs at t_{n+1-alpha_f}: the P1 traction, the
nodal forces and the pressure. The Newton iterate starts from d_n after a restore, so it
needs nothing else; the operator is rebuilt from the case file.

Layout (one ``.npz`` per write window, ``<run_dir>/restart/<name>/<index>.npz``, written by
rank 0 under a temporary name and renamed, coupler/resume.py): per function space the nodes
owned by all ranks, gathered and sorted by their coordinates, with one row of values per node.
Coordinates are the partition-independent key: on reading, every rank finds the row of each of
its nodes (owned and ghost) as the nearest stored node, which must lie within 1e-9 of the mesh
size with no second node that close. A restart written on one number of ranks therefore loads on
any other; the continuation is bit-identical on the same number of ranks (the LU solve of
another partition differs in round-off).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from coupler.participant import ParticipantError
from coupler.resume import read_tree, write_tree

FORMAT = 1
RELATIVE_TOL = 1e-9   # node match, relative to the mesh's bounding box


def _owned(V, array: np.ndarray) -> np.ndarray:
    """The owned rows (one per node, block size columns) of a local array of space V."""
    n, bs = V.dofmap.index_map.size_local, V.dofmap.index_map_bs
    return np.asarray(array[: n * bs]).reshape(n, bs)


def _gather(comm, V, fields: dict) -> dict | None:
    """On rank 0: the owned nodes of every rank sorted by coordinates (x, then y, then z),
    ``x`` and one (n, bs) array per field; None on the other ranks."""
    n = V.dofmap.index_map.size_local
    xs = comm.gather(V.tabulate_dof_coordinates()[:n], root=0)
    parts = {k: comm.gather(v, root=0) for k, v in fields.items()}
    if comm.rank != 0:
        return None
    x = np.concatenate(xs)
    order = np.lexsort(x.T[::-1])
    return {"x": x[order], **{k: np.concatenate(v)[order] for k, v in parts.items()}}


def state_tree(solver, t: float, index: int) -> dict | None:
    """The restart data of ``solver``'s accepted state (on rank 0; None elsewhere)."""
    st = solver.get_state()
    V, Vt, comm = solver.V, solver.Vt, solver.comm
    space = _gather(comm, V, {k: _owned(V, st[k]) for k in ("u_n", "v_n", "a_n", "f_old")})
    traction = _gather(comm, Vt, {"t_old": _owned(Vt, st["t_old"])})
    if comm.rank != 0:
        return None
    return {"format": FORMAT, "index": int(index), "t": float(t), "dt": float(solver.dt.value),
            "model": solver.model, "degree": int(solver.degree), "scheme": solver.scheme.kind,
            "gdim": int(solver.gdim), "ranks": int(comm.size), "p_old": float(st["p_old"]),
            "V": space, "Vt": traction}


def write(solver, path, t: float, index: int) -> None:
    """Write the restart file of window ``index`` (ended at ``t``) atomically; a failure
    (a full disk) is a ParticipantError on every rank naming the file and the window."""
    tree = state_tree(solver, t, index)
    error = None
    if solver.comm.rank == 0:
        try:
            write_tree(path, tree)
        except OSError as exc:
            error = f"cannot write its restart file {path} (window {index}): {exc}"
    error = solver.comm.bcast(error, root=0)
    if error:
        raise ParticipantError(error)


def _rows(stored: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Row of ``stored`` for each local node: the nearest, within the tolerance, and alone."""
    tol = RELATIVE_TOL * max(float(np.ptp(stored, axis=0).max()), 1e-300)
    tree = cKDTree(stored)
    k = 2 if len(stored) > 1 else 1
    dist, rows = tree.query(local, k=k)
    dist, rows = dist.reshape(len(local), k), rows.reshape(len(local), k)
    if np.any(dist[:, 0] > tol):
        raise ValueError(f"{int(np.sum(dist[:, 0] > tol))} nodes of the mesh are not in the file "
                         f"(nearest up to {dist[:, 0].max():.3e} m): another mesh")
    if k == 2 and np.any(dist[:, 1] <= tol):
        raise ValueError("two stored nodes at one place: the mesh has coincident nodes")
    return rows[:, 0]


def _check(tree: dict, solver, t: float, index: int) -> None:
    """The file is this window's and this solver's (same model, degree, scheme, node counts)."""
    if tree.get("format") != FORMAT:
        raise ValueError(f"format {tree.get('format')!r}, this solver reads {FORMAT}")
    if tree["index"] != index or abs(tree["t"] - t) > 1e-9 * max(abs(t), tree["dt"]):
        raise ValueError(f"window {tree['index']} at t = {tree['t']!r}, not window {index} at t = {t!r}")
    have = {"model": solver.model, "degree": solver.degree, "scheme": solver.scheme.kind, "gdim": solver.gdim}
    for key, value in have.items():
        if tree[key] != value:
            raise ValueError(f"written by a wall with {key} = {tree[key]!r}, this one has {value!r}")
    for name, V in (("V", solver.V), ("Vt", solver.Vt)):
        if len(tree[name]["x"]) != V.dofmap.index_map.size_global:
            raise ValueError(f"{len(tree[name]['x'])} nodes of {name}, the mesh has {V.dofmap.index_map.size_global}")


def _local_state(tree: dict, solver) -> dict:
    """``WallSolver.set_state`` arrays of this rank from the stored rows."""
    V, Vt = solver.V, solver.Vt
    rows = _rows(tree["V"]["x"], V.tabulate_dof_coordinates())
    rows_t = _rows(tree["Vt"]["x"], Vt.tabulate_dof_coordinates())
    n_owned = V.dofmap.index_map.size_local
    st = {k: tree["V"][k][rows].reshape(-1) for k in ("u_n", "v_n", "a_n")}
    st["f_old"] = tree["V"]["f_old"][rows[:n_owned]].reshape(-1)
    st["t_old"] = tree["Vt"]["t_old"][rows_t].reshape(-1)
    st["p_old"] = tree["p_old"]
    return st


def load(solver, path, t: float, index: int) -> None:
    """Set ``solver`` to the state of the restart file of window ``index`` (ended at ``t``).
    Every rank reads the file; an error on any rank is a ParticipantError on every rank."""
    error, st = None, None
    try:
        tree = read_tree(path)
        _check(tree, solver, t, index)
        st = _local_state(tree, solver)
    except FileNotFoundError:
        error = f"no restart file for window {index}: {path}"
    except (OSError, KeyError, ValueError) as exc:
        error = f"restart file {path}: {exc}"
    errors = [e for e in solver.comm.allgather(error) if e]
    if errors:
        raise ParticipantError(errors[0])
    solver.set_state(st)
