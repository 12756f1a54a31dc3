"""solid_fenicsx room of the FSI framework (see docs/decisions.md)."""
