#include "fsiSocketCoupler.H"
#include "addToRunTimeSelectionTable.H"

namespace Foam
{
namespace functionObjects
{
    defineTypeNameAndDebug(fsiSocketCoupler, 0);
    addToRunTimeSelectionTable(functionObject, fsiSocketCoupler, dictionary);
}
}


Foam::functionObjects::fsiSocketCoupler::fsiSocketCoupler
(
    const word& name,
    const Time& runTime,
    const dictionary& dict
)
:
    fvMeshFunctionObject(name, runTime, dict),
    session_(mesh_)
{
    read(dict);
}


bool Foam::functionObjects::fsiSocketCoupler::read(const dictionary& dict)
{
    fvMeshFunctionObject::read(dict);
    if (!session_.started())
    {
        session_.start(dict);
    }
    return true;
}


bool Foam::functionObjects::fsiSocketCoupler::execute()
{
    session_.afterStep();
    return true;
}


bool Foam::functionObjects::fsiSocketCoupler::write()
{
    return true;
}
