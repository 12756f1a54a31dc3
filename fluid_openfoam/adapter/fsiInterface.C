#include "fsiInterface.H"
#include "fsiCommands.H"
#include "volFields.H"
#include "pointFields.H"
#include "fvcGrad.H"
#include "IOdictionary.H"
#include "Pstream.H"
#include "OPstream.H"
#include "IPstream.H"
#include <sstream>

namespace Foam
{
namespace fsi
{

namespace
{

template<class T>
Field<T> gatherOnMaster(const Field<T>& local)
{
    List<Field<T>> parts(Pstream::nProcs());
    parts[Pstream::myProcNo()] = local;
    Pstream::gatherList(parts);
    if (!Pstream::master()) return Field<T>();
    label n = 0;
    for (const Field<T>& p : parts) n += p.size();
    Field<T> all(n);
    label k = 0;
    for (const Field<T>& p : parts) { for (const T& v : p) all[k++] = v; }
    return all;
}

//- Send each rank its own slice (Pstream::scatterList would not: it spreads the
//  values a rank does not already hold after a gatherList)
template<class T>
Field<T> scatterFromMaster(const Field<T>& all, const labelList& counts)
{
    if (!Pstream::parRun()) return all;
    if (Pstream::master())
    {
        label k = counts[0];
        for (label proci = 1; proci < Pstream::nProcs(); ++proci)
        {
            OPstream toProc(Pstream::commsTypes::blocking, proci);
            toProc << Field<T>(SubField<T>(all, counts[proci], k));
            k += counts[proci];
        }
        return Field<T>(SubField<T>(all, counts[0], 0));
    }
    IPstream fromMaster(Pstream::commsTypes::blocking, Pstream::masterNo());
    Field<T> mine(fromMaster);
    return mine;
}

labelList countsOnAllRanks(label n)
{
    labelList c(Pstream::nProcs(), 0);
    c[Pstream::myProcNo()] = n;
    Pstream::gatherList(c);
    Pstream::scatterList(c);
    return c;
}

} // End anonymous namespace


std::string interface::checkPatches
(
    const fvMesh& mesh, const wordList& names, const wordList& monitors
)
{
    if (names.empty()) return "no interface patches given (keyword 'patches')";
    wordList all(names);
    all.append(monitors);
    for (const word& n : all)
    {
        if (mesh.boundaryMesh().findPatchID(n) < 0)
        {
            std::ostringstream os;
            os << "unknown patch '" << n << "'; the mesh has patches:";
            for (const word& p : mesh.boundaryMesh().names()) os << " " << p;
            return os.str();
        }
    }
    return "";
}


interface::interface
(
    const fvMesh& mesh, const wordList& patches, scalar rho, scalar nu,
    const word& pName, const word& UName, const wordList& monitors
)
:
    mesh_(mesh), names_(patches), ids_(patches.size()),
    monitorNames_(monitors), monitorIds_(monitors.size()), rho_(rho), nu_(nu),
    pName_(pName), UName_(UName),
    moving_(mesh.foundObject<pointVectorField>("pointDisplacement")),
    faceCounts_(patches.size()), pointCounts_(patches.size())
{
    if (nu_ <= 0 && mesh.foundObject<IOdictionary>("transportProperties"))
    {
        const IOdictionary& tp = mesh.lookupObject<IOdictionary>("transportProperties");
        nu_ = dimensionedScalar("nu", dimViscosity, tp).value();
    }
    forAll(monitorNames_, i)
    {
        monitorIds_[i] = mesh.boundaryMesh().findPatchID(monitorNames_[i]);
    }
    forAll(names_, i)
    {
        ids_[i] = mesh.boundaryMesh().findPatchID(names_[i]);
        const polyPatch& pp = mesh.boundaryMesh()[ids_[i]];
        faceCounts_[i] = countsOnAllRanks(pp.size());
        pointCounts_[i] = countsOnAllRanks(pp.nPoints());
        if (moving_)
        {
            const pointVectorField& pd = mesh.lookupObject<pointVectorField>("pointDisplacement");
            if (pd.boundaryField()[ids_[i]].type() != "fixedValue")
            {
                FatalErrorInFunction << "fsiSocketCoupler: pointDisplacement on patch '"
                    << names_[i] << "' must be fixedValue, is "
                    << pd.boundaryField()[ids_[i]].type() << exit(FatalError);
            }
        }
    }
}


void interface::sendGeometry(socketLink& link) const
{
    forAll(ids_, i)
    {
        const label id = ids_[i];
        vectorField Cf(gatherOnMaster<vector>(mesh_.Cf().boundaryField()[id]));
        vectorField Sf(gatherOnMaster<vector>(mesh_.Sf().boundaryField()[id]));
        vectorField pts(gatherOnMaster<vector>(mesh_.boundaryMesh()[id].localPoints()));
        if (Pstream::master())
        {
            std::ostringstream os;
            os << command::PATCH << " name=" << names_[i] << " faces=" << Cf.size() << " points=" << pts.size();
            link.sendText(os.str());
            link.sendVectors(Cf);
            link.sendVectors(Sf);
            link.sendVectors(pts);
            link.sendLabels(faceCounts_[i]);
            link.sendLabels(pointCounts_[i]);
        }
    }
}


void interface::sendForces(socketLink& link) const
{
    const volScalarField& p = mesh_.lookupObject<volScalarField>(pName_);
    const volVectorField& U = mesh_.lookupObject<volVectorField>(UName_);
    tmp<volTensorField> tgradU = fvc::grad(U);
    const volTensorField& gradU = tgradU();
    auto pressureForce = [&](label id)
    {
        return vectorField(rho_*p.boundaryField()[id]*mesh_.Sf().boundaryField()[id]);
    };
    auto viscousForce = [&](label id)
    {
        const vectorField& Sf = mesh_.Sf().boundaryField()[id];
        return vectorField(-(Sf & (rho_*nu_*dev(twoSymm(gradU.boundaryField()[id])))));
    };
    forAll(ids_, i)
    {
        const label id = ids_[i];
        vectorField fp(pressureForce(id));
        vectorField fv(viscousForce(id));
        vectorField fpAll(gatherOnMaster(fp));
        vectorField fvAll(gatherOnMaster(fv));
        if (Pstream::master())
        {
            link.sendVectors(fpAll);
            link.sendVectors(fvAll);
        }
    }
    vectorField totals(monitorIds_.size(), Zero);
    forAll(monitorIds_, i)
    {
        totals[i] = gSum(pressureForce(monitorIds_[i]) + viscousForce(monitorIds_[i]));
    }
    if (Pstream::master()) link.sendVectors(totals);
}


void interface::sendPositions(socketLink& link) const
{
    forAll(ids_, i)
    {
        vectorField pts(gatherOnMaster<vector>(mesh_.boundaryMesh()[ids_[i]].localPoints()));
        if (Pstream::master()) link.sendVectors(pts);
    }
}


void interface::receiveDisplacements(socketLink& link, bool apply)
{
    forAll(ids_, i)
    {
        vectorField all;
        label nRows = 0;
        if (Pstream::master())
        {
            all = link.recvVectors(-1);
            nRows = all.size();
            label nExpected = sum(pointCounts_[i]);
            if (nRows != 0 && nRows != nExpected)
            {
                FatalErrorInFunction << "fsiSocketCoupler: patch '" << names_[i] << "' has "
                    << nExpected << " points, coupler sent " << nRows << " displacements"
                    << exit(FatalError);
            }
        }
        Pstream::scatter(nRows);
        if (nRows == 0 || !apply) continue;   // no motion data for this patch
        if (!moving_)
        {
            if (Pstream::master() && max(mag(all)) > 0)
            {
                FatalErrorInFunction << "fsiSocketCoupler: displacement sent for patch '"
                    << names_[i] << "' but the mesh has no pointDisplacement (static mesh)"
                    << exit(FatalError);
            }
            continue;
        }
        vectorField local(scatterFromMaster(all, pointCounts_[i]));
        pointVectorField& pd =
            const_cast<fvMesh&>(mesh_).lookupObjectRef<pointVectorField>("pointDisplacement");
        pd.boundaryFieldRef()[ids_[i]] == local;
    }
}

} // End namespace fsi
} // End namespace Foam
