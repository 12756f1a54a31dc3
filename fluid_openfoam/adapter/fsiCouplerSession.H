/*---------------------------------------------------------------------------*\
    fsiCouplerSession: pimpleFoam's side of one coupled run.

    Owns the link to the coupler (fsi::socketLink), the coupled patches
    (fsi::interface) and the window checkpoint (fsi::checkpoint). The function
    object fsiSocketCoupler only forwards its two hooks here:

      start()      before step 1: connect, HELLO + geometry, create the old-time
                   levels the first step would create lazily, obey
      afterStep()  after each step: FORCES + force frames, obey

    Obey: answer commands (fsiCommands.H; one per call of the coupler's
    participant contract) until one hands control back to pimpleFoam:

      SAVE                checkpoint the state now (a window start)       -> OK
      RESTORE             roll back to that checkpoint now                -> OK
      SOLVE + displ.      apply the displacements, return: one step is solved
      ACCEPT write=0|1    the step is accepted; write the fields now if 1 -> OK
      POSITIONS           -> the current patch points
      EXCHANGE + displ.   -> forces (displacements not applied: times the link)
      FINISH              end the run (endTime = now)  -> BYE steps=N repeats=R
      ABORT               back to the last accepted state (the checkpoint, when
                          saved after the last ACCEPT), write it unless it is
                          on disk already, end the run -> BYE aborted time=T
                          (no time: an unaccepted step without a checkpoint
                          cannot be undone, and nothing is written)

    Contract checks (each an ERROR to the coupler): SAVE after an unaccepted
    step, RESTORE without a SAVE since the last ACCEPT, SOLVE on top of an
    unaccepted step.

    A time folder is complete or absent: after writeNow() every rank writes
    the marker <time>/.fsi-complete (completeMarker) into its own folder, so a
    solver killed while writing leaves a folder without it, which a resume
    ignores (fluid_openfoam/restart.py).

    Every failure during start() ends pimpleFoam (FatalError does not throw
    there): no uncoupled run when the coupler cannot be reached.

    The end time is extended while coupling (a step at t >= endTime could not
    be repeated) and set to the current time by FINISH and ABORT. Fields are
    written only by ACCEPT and ABORT, so an unconverged pass is never written;
    the case's controlDict must not write by schedule (FluidCase sees to it).
\*---------------------------------------------------------------------------*/

#ifndef fsiCouplerSession_H
#define fsiCouplerSession_H

#include "fvMesh.H"
#include "fsiSocket.H"
#include "fsiInterface.H"
#include "fsiCheckpoint.H"
#include <map>
#include <string>

namespace Foam
{
namespace fsi
{

//- The file in a time folder that says it was written completely
constexpr const char* completeMarker = ".fsi-complete";

class couplerSession
{
    typedef std::map<std::string, std::string> arguments;

    const fvMesh& mesh_;
    socketLink link_;
    autoPtr<interface> interface_;
    checkpoint checkpoint_;
    label nSteps_;
    label nRepeats_;
    //- The fields hold a solved step that is neither accepted nor rolled back
    bool unaccepted_;
    //- The checkpoint was saved after the last ACCEPT (it holds that state)
    bool savedThisWindow_;
    //- The last accepted state is on disk (the initial state is)
    bool written_;

    Time& time() const;
    fvMesh& mesh() const;
    void sendHello(const dictionary& dict);
    //- Answer commands until SOLVE, FINISH or ABORT
    void obey();
    //- The commands answered without handing control back; false: unknown
    bool answer(const std::string& word, const arguments& args);
    void save();
    void restore();
    void solve();
    //- Write the fields now, then the completeness marker
    void write();
    void accept(bool write);
    void finish();
    void abort();
    //- A text frame from the master rank
    void reply(const std::string& text);
    //- Stop with a message that the coupler also receives
    void fail(const std::string& msg);

public:

    explicit couplerSession(const fvMesh& mesh);

    bool started() const { return interface_.valid(); }
    void start(const dictionary& dict);
    void afterStep();
};

} // End namespace fsi
} // End namespace Foam

#endif
