"""mesh_motion room of the FSI framework (see docs/decisions.md and docs/mesh_motion.md):
the seed's distortion-stiffened pseudo-elastic mesh (seed 001, Eqs. 26-32) as the OpenFOAM
motion diffusivity ``distortionStiffened`` (libfsiMeshMotion.so), the dynamicMeshDict settings
generated from a case file (:mod:`mesh_motion.settings`), and the mesh-quality guard
(:mod:`mesh_motion.guard`, fed by the ``fsiMeshQuality`` function object)."""
