"""mesh_motion room of the FSI framework (docs/mesh_motion.md): the distortion-stiffened
pseudo-elastic mesh of the aortic-arch paper (cited as *seed 001*, Eqs. 26-32;
docs/references.md section 7) as the OpenFOAM motion diffusivity ``distortionStiffened``
(libfsiMeshMotion.so), the dynamicMeshDict settings generated from a case file
(:mod:`mesh_motion.settings`), the mesh-quality guard (:mod:`mesh_motion.guard`, fed by the
``fsiMeshQuality`` function object) and moveMesh reach runs (:mod:`mesh_motion.movemesh`)."""
