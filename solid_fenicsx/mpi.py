"""``from .mpi import MPI``: mpi4py, initialised so that this process's MPI opens no network
listener (issue 17 item 6; measurements in docs/solid.md, "MPI in the coupler's process").

The dolfinx wheel's MPICH (ch4, UCX netmod) opens a TCP listener on every interface at
``MPI_Init``, even in a singleton (the coupler's process): one on 127.0.0.1 and one on the
machine's external address. With ``UCX_TLS=self,sm`` UCX uses only loopback-to-self and shared
memory: no TCP socket at all, and ranks started by the venv's ``mpiexec`` on one machine still
talk through shared memory. ``FI_PROVIDER=shm`` does the same for the libfabric netmod
(``MPIR_CVAR_CH4_NETMOD=ofi``). Each variable is set only if the caller has not set it
(``UCX_TLS=all`` gives UCX's default back, e.g. for a solid spread over several nodes), and only
for ``MPI_Init``: it is removed again afterwards, so children of this process (``mpiexec``,
OpenFOAM's OpenMPI, which also reads ``UCX_*``) get the caller's environment.

PETSc is initialised here too, with ``-no_signal_handler``: PETSc's own handler would take
SIGTERM (and SIGINT's siblings) from the coupler, print a "Caught signal" error and call
MPI_Abort, so the coupler's clean stop (participants aborted, history closed, exit 143) would
never run. Python's handlers stay in charge; a crash in compiled code still ends the process.

Every module of this room imports MPI from here, before dolfinx and petsc4py.

:func:`rank_command` is how the wall is started on M ranks (``n_procs`` in the case file,
solid_fenicsx/ranks.py): the venv's ``mpiexec.gforker``, which runs the ranks on this machine
and, unlike hydra's ``mpiexec`` (a control port on 0.0.0.0), opens no listening socket; the
ranks then talk through shared memory (``UCX_TLS=self,sm`` above). ``FSI_SOLID_MPIEXEC`` names
another launcher (hydra's ``mpiexec`` with a host file, a cluster's ``srun``), run as
``<launcher> -n M <command>``.
"""

from __future__ import annotations

import os
import shlex
import sys
from pathlib import Path

LOCAL_ONLY = {"UCX_TLS": "self,sm", "FI_PROVIDER": "shm"}


def local_settings(environ) -> dict[str, str]:
    """The variables of :data:`LOCAL_ONLY` that ``environ`` does not set yet. Nothing when
    mpi4py's MPI is already initialised (the settings would come too late)."""
    if "mpi4py.MPI" in sys.modules:
        return {}
    return {k: v for k, v in LOCAL_ONLY.items() if k not in environ}


_SET = local_settings(os.environ)
os.environ.update(_SET)
try:
    from mpi4py import MPI  # noqa: E402  (MPI_Init reads the settings)
finally:
    for _name in _SET:
        os.environ.pop(_name, None)

import petsc4py  # noqa: E402

if "petsc4py.PETSc" not in sys.modules:           # later calls of init() are no-ops
    petsc4py.init(["python", "-no_signal_handler"])   # argv[0], then the options


def rank_command(n: int, argv: list[str], environ=os.environ) -> list[str]:
    """The command that runs ``argv`` on ``n`` ranks of the venv's MPICH (module docstring)."""
    given = environ.get("FSI_SOLID_MPIEXEC")
    launcher = shlex.split(given) if given else [str(Path(sys.prefix) / "bin" / "mpiexec.gforker")]
    return [*launcher, "-n", str(int(n)), *argv]


__all__ = ["MPI", "LOCAL_ONLY", "local_settings", "rank_command"]
