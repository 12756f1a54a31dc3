/*---------------------------------------------------------------------------*\
    fsiCheckpoint: the state of a time window, for implicit coupling.

    What is saved (and why this is enough, measured in docs/decisions.md and
    by `make check-fluid`: repeated windows are bit-identical to single passes):
      - time value and index;
      - every registered vol, surface and point field of every primitive type,
        found by walking the mesh's object registry in sorted order (so all ranks
        agree and a field added by a new model is never missed), with all of its
        old-time levels (levels named *_0 are reached through their parent);
      - the mesh points and the mesh-motion flux meshPhi (not registered).
    V0/V00 and oldPoints need no saving: they are rebuilt when the step is
    re-advanced.

    Restore order matters: the first write into a field at the rewound time
    index shifts its old-time levels, so the current level is written first and
    the old levels after it.

    Design note: values are kept as plain Fields, never as registered copies
    (a copy made with the GeometricField copy constructors would register
    itself and be written to the time folders).
\*---------------------------------------------------------------------------*/

#ifndef fsiCheckpoint_H
#define fsiCheckpoint_H

#include "fvMesh.H"
#include <memory>
#include <vector>

namespace Foam
{
namespace fsi
{

class checkpointEntry
{
public:
    virtual ~checkpointEntry() = default;
    virtual void restore(fvMesh& mesh) const = 0;
    virtual const word& name() const = 0;
};

class checkpoint
{
    bool valid_;
    scalar time_;
    label timeIndex_;
    bool moving_;
    pointField points_;
    std::vector<std::unique_ptr<checkpointEntry>> entries_;

public:
    checkpoint() : valid_(false), time_(0), timeIndex_(0), moving_(false) {}

    void save(const fvMesh& mesh);
    void restore(fvMesh& mesh) const;
};

//- Old-time levels are created lazily, on first use inside the first step, as
//  a copy of the field at that moment (boundary values already updated for the
//  step). A rollback cannot recreate that moment, so before the first step every
//  vol and surface field gets the levels the time scheme needs (1 for Euler, 2
//  otherwise) from the initial state, and a dynamic mesh is moved onto itself so
//  its motion flux and the flux's old levels exist (measured: without this a
//  repeated first window differed, U_0 boundary values with Euler, phi_0 and
//  meshPhi_0 with backward). Done for every run, checkpointed or not, so a
//  single pass and a repeated window take the same first step.
void prepareOldTimes(const fvMesh& mesh);

} // End namespace fsi
} // End namespace Foam

#endif
