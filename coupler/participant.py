"""The participant contract: the only thing the coupler knows about a solver.

A participant (an OpenFOAM fluid, a FEniCSx wall, a 1-D tube model, a replay of recorded
data, ...) does five things:

1. ``start()`` once: launch or build itself and return its interface meshes, by name.
2. ``solve_begin(window, inputs)`` / ``solve_end()`` per coupling iteration: take the input
   data for the window (arrays on its own interface meshes) and return its output data.
   The split lets a parallel (Jacobi) scheme start every participant before waiting for any:
   a participant in another process (OpenFOAM) only *sends* in ``solve_begin`` and *waits*
   in ``solve_end``, so the solvers really compute at the same time. An in-process
   participant may simply compute in ``solve_begin``.
3. ``save_state()`` / ``restore_state()``: checkpoint at the start of every window (every
   scheme, so that an abort can still write the last accepted window), and roll back to it
   before the window is iterated again (implicit schemes only).
4. ``accept(window)``: the window is converged (or accepted); advance, write outputs if
   ``window.write`` says so.
5. ``finish()``: stop cleanly; ``abort(reason)``: stop after an error, keeping what was
   written so far. ``abort`` may come at any time after construction: before ``start()``,
   or while ``start()`` is being interrupted (Ctrl-C, SIGTERM); it must then end whatever
   ``start()`` launched. ``kill()``: the second Ctrl-C; end every child process at once
   (SIGKILL), without waiting or talking to it; it must not block.

Around them, the runner (coupler/case.py) gives, right after construction: ``run_dir`` (the
run's output directory, an attribute) and ``set_timeouts(solve, connect)``; on a resumed run it
calls ``resume_at(t, index)`` before ``start()``. A participant writes its restart data in
``accept`` of a write window (``window.write``), complete or absent (temporary name, rename).

It also says what it can do (:class:`Needs`): whether it can checkpoint (implicit schemes
require it; the others call ``save_state`` only on participants that can) and whether it
computes in another process (parallel schemes start those first).

Data are plain numpy arrays, shaped ``(n_points, n_components)`` on the named mesh that the
participant declares for each data name in :attr:`Participant.reads` and
:attr:`Participant.writes`. Units are SI: forces in N (2-D: N per unit depth, the fluid side
divides by its mesh depth), displacements in m.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class InterfaceMesh:
    """Points of one interface mesh of one participant.

    ``points`` are (n, 3) coordinates (z = 0 for 2-D participants). ``area_vectors`` are the
    optional (n, 3) face area vectors when the points are face centres (the fluid side), used by
    conservative mapping checks and by pressure/traction conversions. ``depth`` is the thickness
    of a one-cell-thick 2-D fluid mesh (None for genuinely 2-D or 3-D meshes).
    """

    name: str
    points: np.ndarray
    area_vectors: np.ndarray | None = None
    depth: float | None = None

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] not in (2, 3):
            raise ValueError(f"interface mesh {self.name!r}: points must be (n, 2|3), got {pts.shape}")
        if pts.shape[1] == 2:
            pts = np.column_stack([pts, np.zeros(len(pts))])
        object.__setattr__(self, "points", pts)

    @property
    def size(self) -> int:
        return len(self.points)


@dataclass(frozen=True)
class Window:
    """One time window: index n (1-based), its start time and size, the current iteration
    (1-based) and whether accepting it should write outputs (every ``write_interval`` windows
    and the last)."""

    index: int
    t_start: float
    dt: float
    iteration: int = 1
    write: bool = False

    @property
    def t_end(self) -> float:
        return self.t_start + self.dt


@dataclass(frozen=True)
class Needs:
    """What the schemes need to know of a participant."""

    checkpoint: bool = True          # can it roll back (needed by implicit schemes)?
    separate_process: bool = False   # computes in another process (overlaps in Jacobi schemes)


class ParticipantError(RuntimeError):
    """A participant failed: the message names the cause and, for external solvers, shows the
    tail of the solver log."""


class Participant(abc.ABC):
    """Base class of every participant. Subclasses set ``name``, ``reads`` and ``writes``
    (data name -> interface mesh name) and implement the abstract methods."""

    name: str = "participant"
    reads: dict[str, str] = {}
    writes: dict[str, str] = {}
    needs: Needs = Needs()
    # Optional (compatible extensions used by the case runner, see docs/coupler.md):
    #   DEFAULTS: dict   parameter -> default; if present, the case-file validator rejects
    #                    unknown parameters and checks types against the defaults
    #   UNITS: dict      parameter -> dimension ("length", "time", "pressure", ...): the case
    #                    file may then give "5 mm" for it
    components: dict[str, int] = {}  # data name -> components per point (default 3)
    run_dir = None                   # the run's output directory (a Path), set before start()
    solve_timeout: float | None = None     # s, set_timeouts(): one solve's limit (None: none)
    connect_timeout: float | None = None   # s, set_timeouts(): start()'s limit to connect

    def __init__(self):
        self._pending: dict[str, np.ndarray] | None = None
        self.timings: dict[str, float] = {}

    @classmethod
    def from_config(cls, name: str, params: dict, case_dir=None) -> "Participant":
        """Construct from the validated ``[participants.<name>]`` table of a case file (without
        starting anything). Default: ``cls(**params)``, then set ``name`` and ``case_dir``.
        Override when the constructor needs something else."""
        obj = cls(**params)
        obj.name = name
        obj.case_dir = case_dir
        return obj

    def initial_data(self) -> dict[str, np.ndarray]:
        """Values of written data before the first solve (default: zeros)."""
        return {}

    # -- once -------------------------------------------------------------------------------
    @abc.abstractmethod
    def start(self) -> dict[str, InterfaceMesh]:
        """Launch/build and return the interface meshes by name."""

    # -- per coupling iteration -------------------------------------------------------------
    def solve_begin(self, window: Window, inputs: dict[str, np.ndarray]) -> None:
        """Start solving the window with ``inputs``. Default: solve now, in process."""
        self._pending = self.solve(window, inputs)

    def solve_end(self) -> dict[str, np.ndarray]:
        """Wait for and return the outputs of the solve started by :meth:`solve_begin`."""
        out, self._pending = self._pending, None
        if out is None:
            raise ParticipantError(f"{self.name}: solve_end() without solve_begin()")
        return out

    def solve(self, window: Window, inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Solve the window in process (override this, or both begin/end)."""
        raise NotImplementedError

    # -- implicit coupling --------------------------------------------------------------------
    def save_state(self) -> None:
        """Checkpoint the state at the start of the current window."""

    def restore_state(self) -> None:
        """Roll back to the last checkpoint."""

    # -- window end ---------------------------------------------------------------------------
    def accept(self, window: Window) -> None:
        """The window is accepted: commit the state, write outputs if ``window.write``."""

    def finish(self) -> None:
        """Stop cleanly after the last window."""

    def abort(self, reason: str) -> None:
        """Stop after an error; keep everything written so far. Called on every constructed
        participant, also before ``start()`` or after an interrupted ``start()``."""
        self.finish()

    def kill(self) -> None:
        """End every process of this participant at once (the second Ctrl-C: the coupler exits
        right after, without ``abort``). Must not block or raise. Default: nothing to kill."""

    # -- run set-up (coupler/case.py) -------------------------------------------------------------
    def set_timeouts(self, solve: float | None, connect: float | None) -> None:
        """The case's ``[run] solve_timeout`` and ``connect_timeout`` (s): called before
        ``start()``, and again when the coupler has derived the solve timeout from the first
        windows. A participant that waits for another process must give up a solve
        (``solve_begin`` to ``solve_end``) after ``solve`` seconds and ``start()``'s connection
        after ``connect`` seconds, raising :class:`ParticipantError` with its name and its log's
        tail. ``None``: no solve limit / the participant's own connect default (kept here)."""
        self.solve_timeout = solve
        if connect is not None:
            self.connect_timeout = connect

    def resume_at(self, t: float, index: int) -> None:
        """Continue a run after write window ``index`` (ended at time ``t``), from the restart
        data written in ``accept`` of that window. Called before ``start()``, which then
        restores that state instead of the initial one and deletes nothing. ``index`` may be
        an earlier write window than the last one the participant wrote (the coupler's state
        is written after every participant accepted): keep the restart data of all write
        windows, or at least of the last two. Default: this type cannot resume."""
        raise ParticipantError(f"participant {self.name!r} ({type(self).__name__}) cannot resume: "
                               "it does not implement resume_at()")

