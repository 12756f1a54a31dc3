"""The words of the socket link to the OpenFOAM adapter: the coupler's one place for them.

The adapter's list is ``fluid_openfoam/adapter/fsiCommands.H``; tests/test_fluid_commands.py
checks that the two agree. Each contract call of :class:`~fluid_openfoam.participant.
OpenFOAMParticipant` is one command, and the adapter answers it at once:

    save_state()      SAVE                  checkpoint the fields now            -> OK
    restore_state()   RESTORE               roll back to that checkpoint now     -> OK
    solve_begin()     SOLVE + displacements pimpleFoam solves one step
    solve_end()                             <- FORCES + force frames (after the step)
    accept(window)    ACCEPT write=0|1      write the fields now if asked        -> OK
    finish()          FINISH                end the run                          -> BYE
    abort(reason)     ABORT                 back to the last accepted state,
                                            write it, end the run                -> BYE

Two more are for checks and benchmarks: POSITIONS (reply: the patch points) and EXCHANGE +
displacements (reply: forces, the displacements not applied; times the link alone). The
adapter's first frame on a new connection is CONNECT version=.. token=.. (the run's token from
the controlDict: the coupler admits no other connection); before the first command it then
sends HELLO and one PATCH per coupled patch; a message that starts with ERROR ends the run on
both sides.
"""

PROTOCOL_VERSION = 3   # CONNECT version=...: a stale adapter library is named, not misread

# coupler -> adapter
SAVE = "SAVE"
RESTORE = "RESTORE"
SOLVE = "SOLVE"
ACCEPT = "ACCEPT"
FINISH = "FINISH"
ABORT = "ABORT"
POSITIONS = "POSITIONS"
EXCHANGE = "EXCHANGE"

# adapter -> coupler
CONNECT = "CONNECT"
HELLO = "HELLO"
PATCH = "PATCH"
FORCES = "FORCES"
OK = "OK"
BYE = "BYE"
ERROR = "ERROR"
