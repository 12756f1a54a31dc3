"""fluid_openfoam room of the FSI framework (see docs/decisions.md)."""
