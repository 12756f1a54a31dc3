#include "fsiCheckpoint.H"
#include "volFields.H"
#include "surfaceFields.H"
#include "pointFields.H"
#include "Time.H"
#include "GAMGAgglomeration.H"

namespace Foam
{
namespace fsi
{

namespace
{

// Boundary values: fv and fvs patch fields hold values; point patch fields are
// re-derived from the internal point field and the patch conditions.
template<class Type, template<class> class PatchField, class GeoMesh>
void saveBoundary(const GeometricField<Type, PatchField, GeoMesh>& f, List<Field<Type>>& out)
{
    out.setSize(f.boundaryField().size());
    forAll(out, patchi) { out[patchi] = f.boundaryField()[patchi]; }
}

template<class Type>
void saveBoundary(const GeometricField<Type, pointPatchField, pointMesh>&, List<Field<Type>>& out)
{
    out.clear();
}

template<class Type, template<class> class PatchField, class GeoMesh>
void restoreBoundary(GeometricField<Type, PatchField, GeoMesh>& f, const List<Field<Type>>& in)
{
    auto& bf = f.boundaryFieldRef();
    forAll(in, patchi) { bf[patchi] == in[patchi]; }
}

template<class Type>
void restoreBoundary(GeometricField<Type, pointPatchField, pointMesh>&, const List<Field<Type>>&)
{}


template<class Type, template<class> class PatchField, class GeoMesh>
class fieldEntry : public checkpointEntry
{
    typedef GeometricField<Type, PatchField, GeoMesh> fieldType;

    word name_;
    List<Field<Type>> internal_;
    List<List<Field<Type>>> boundary_;

protected:

    virtual fieldType* lookup(fvMesh& mesh) const
    {
        if (!mesh.foundObject<fieldType>(name_)) return nullptr;
        return &mesh.lookupObjectRef<fieldType>(name_);
    }

public:

    explicit fieldEntry(const fieldType& f)
    :
        name_(f.name())
    {
        const label nLevels = f.nOldTimes() + 1;
        internal_.setSize(nLevels);
        boundary_.setSize(nLevels);
        const fieldType* p = &f;
        for (label l = 0; l < nLevels; ++l)
        {
            internal_[l] = p->primitiveField();
            saveBoundary(*p, boundary_[l]);
            if (l + 1 < nLevels) p = &p->oldTime();
        }
    }

    const word& name() const { return name_; }

    void restore(fvMesh& mesh) const
    {
        fieldType* f = lookup(mesh);
        if (!f)
        {
            WarningInFunction << "field " << name_ << " vanished since the checkpoint" << endl;
            return;
        }
        // Levels that appeared after the checkpoint (a scheme creates its
        // old-time field on first use) take the deepest saved level: that is
        // what the first use would have copied.
        const label nLevels = max(f->nOldTimes() + 1, internal_.size());
        fieldType* p = f;
        for (label l = 0; l < nLevels; ++l)
        {
            const label s = min(l, internal_.size() - 1);
            p->primitiveFieldRef() = internal_[s];
            restoreBoundary(*p, boundary_[s]);
            if (l + 1 < nLevels) p = &p->oldTime();
        }
    }
};

//- The mesh-motion flux is not registered: reach it through the mesh
class meshPhiEntry : public fieldEntry<scalar, fvsPatchField, surfaceMesh>
{
protected:
    surfaceScalarField* lookup(fvMesh& mesh) const { return &mesh.setPhi(); }
public:
    explicit meshPhiEntry(const surfaceScalarField& f) : fieldEntry(f) {}
};

template<class Type, template<class> class PatchField, class GeoMesh>
void collect(const fvMesh& mesh, std::vector<std::unique_ptr<checkpointEntry>>& entries)
{
    typedef GeometricField<Type, PatchField, GeoMesh> fieldType;
    for (const word& n : mesh.sortedNames<fieldType>())
    {
        if (n.ends_with("_0")) continue;   // old-time level: saved with its parent
        entries.emplace_back
        (
            new fieldEntry<Type, PatchField, GeoMesh>(mesh.lookupObject<fieldType>(n))
        );
    }
}

template<template<class> class PatchField, class GeoMesh>
void collectAllTypes(const fvMesh& mesh, std::vector<std::unique_ptr<checkpointEntry>>& entries)
{
    collect<scalar, PatchField, GeoMesh>(mesh, entries);
    collect<vector, PatchField, GeoMesh>(mesh, entries);
    collect<sphericalTensor, PatchField, GeoMesh>(mesh, entries);
    collect<symmTensor, PatchField, GeoMesh>(mesh, entries);
    collect<tensor, PatchField, GeoMesh>(mesh, entries);
}

//- Give every vol and surface field the old-time levels the time scheme needs
template<class Type, template<class> class PatchField, class GeoMesh>
void createOldTimes(const fvMesh& mesh, label nLevels)
{
    typedef GeometricField<Type, PatchField, GeoMesh> fieldType;
    for (const word& n : mesh.sortedNames<fieldType>())
    {
        if (n.ends_with("_0")) continue;
        const fieldType& f = mesh.lookupObject<fieldType>(n);
        const fieldType* p = &f;
        for (label l = 0; l < nLevels; ++l) p = &p->oldTime();
    }
}

label schemeLevels(const fvMesh& mesh)
{
    ITstream& is = const_cast<fvMesh&>(mesh).ddtScheme("default");
    const word scheme(is);
    return (scheme == "Euler" || scheme == "steadyState") ? 1 : 2;
}

} // End anonymous namespace


void prepareOldTimes(const fvMesh& mesh)
{
    // A dynamic mesh that has not moved yet has no motion flux; backward's
    // meshPhi() reads its old level, created lazily in the first step. Move
    // the mesh onto itself (zero swept volumes) so the flux and its old levels
    // exist from the initial state, in single passes and repeats alike.
    if (mesh.dynamic() && !mesh.moving())
    {
        const pointField p0(mesh.points());
        const_cast<fvMesh&>(mesh).movePoints(p0);
    }
    const label n = schemeLevels(mesh);
    if (mesh.moving())
    {
        const surfaceScalarField* phi = &mesh.phi();
        for (label l = 0; l < n; ++l) phi = &phi->oldTime();
    }
    createOldTimes<scalar, fvPatchField, volMesh>(mesh, n);
    createOldTimes<vector, fvPatchField, volMesh>(mesh, n);
    createOldTimes<scalar, fvsPatchField, surfaceMesh>(mesh, n);
    createOldTimes<vector, fvsPatchField, surfaceMesh>(mesh, n);
}


void checkpoint::save(const fvMesh& mesh)
{
    entries_.clear();
    time_ = mesh.time().value();
    timeIndex_ = mesh.time().timeIndex();
    moving_ = mesh.moving();
    points_ = mesh.points();
    collectAllTypes<fvPatchField, volMesh>(mesh, entries_);
    collectAllTypes<fvsPatchField, surfaceMesh>(mesh, entries_);
    collectAllTypes<pointPatchField, pointMesh>(mesh, entries_);
    if (moving_)
    {
        entries_.emplace_back(new meshPhiEntry(mesh.phi()));
    }
    valid_ = true;
}


void checkpoint::restore(fvMesh& mesh) const
{
    if (!valid_)
    {
        FatalErrorInFunction << "fsiSocketCoupler: rollback without a checkpoint" << exit(FatalError);
    }
    Time& runTime = const_cast<Time&>(mesh.time());
    runTime.setTime(time_, timeIndex_);
    if (mesh.moving() || moving_)
    {
        mesh.movePoints(points_);
    }
    for (const auto& e : entries_)
    {
        e->restore(mesh);
    }
    // A cached GAMG agglomeration can survive the rewind; the uninterrupted run
    // builds it from the geometry of the step being solved, so drop it here.
    auto aggs = mesh.thisDb().lookupClass<GAMGAgglomeration>();
    forAllIters(aggs, iter)
    {
        const_cast<objectRegistry&>(mesh.thisDb()).checkOut
        (
            const_cast<GAMGAgglomeration&>(**iter)
        );
    }
}

} // End namespace fsi
} // End namespace Foam
