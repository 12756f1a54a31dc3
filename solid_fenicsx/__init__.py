"""solid_fenicsx room of the FSI framework (docs/solid.md): the layered-wall solid in dolfinx
(:class:`~solid_fenicsx.solver.WallSolver`) as the coupler's participant ``fenicsx-wall``
(:class:`~solid_fenicsx.participant.FenicsxWallParticipant`), and the monolithic
fictitious-domain valve path (:mod:`solid_fenicsx.valve`, docs/valve.md).

The code cites the two papers the project is built from as *seed 001* (the aortic-arch paper)
and *seed 000* (the valve paper, De Hart et al. 2003), docs/references.md section 7."""
