/*---------------------------------------------------------------------------*\
    fsiSocketCoupler: function object that puts pimpleFoam under the control of
    the Python coupler (fluid_openfoam/participant.py), over a local socket.

    A forwarder: the coupled run is fsi::couplerSession (fsiCouplerSession.H:
    the commands and what each does), which owns the link, the patches and the
    window checkpoint.

    Hooks (v1912 order: runTime.run() calls execute() at the end of step n,
    which is also the start of step n+1; the constructor runs before step 1):
      constructor, read()  : session start (once; a re-read of a modified
                             controlDict leaves the link as it is)
      execute()            : session afterStep

    Dictionary:
        type      fsiSocketCoupler;
        libs      ("libfsiSocketCoupler.so");
        address   "unix:/path/to/socket";  // or tcp:host:port
        token     "...";       // the run's token: the first frame (CONNECT) carries it
        patches   (flap);
        monitorPatches (cylinder); // optional: total force reported every step
        rho       1000;        // density: p and stress are kinematic
        nu        1e-3;        // optional: default from transportProperties
        p         p;  U  U;    // field names (optional)
        timeout   3600;        // s without word from the coupler before giving up
        connectTimeout 60;     // s to find the coupler listening (then FatalError:
                               // the solver never runs uncoupled)
\*---------------------------------------------------------------------------*/

#ifndef functionObjects_fsiSocketCoupler_H
#define functionObjects_fsiSocketCoupler_H

#include "fvMeshFunctionObject.H"
#include "fsiCouplerSession.H"

namespace Foam
{
namespace functionObjects
{

class fsiSocketCoupler
:
    public fvMeshFunctionObject
{
    fsi::couplerSession session_;

public:

    TypeName("fsiSocketCoupler");

    fsiSocketCoupler(const word& name, const Time& runTime, const dictionary& dict);

    virtual ~fsiSocketCoupler() = default;

    virtual bool read(const dictionary& dict);
    virtual bool execute();
    virtual bool write();
    //- Re-entrant: called by the mesh during a restore too
    virtual void movePoints(const polyMesh&) {}
    virtual void updateMesh(const mapPolyMesh&) {}
};

} // End namespace functionObjects
} // End namespace Foam

#endif
