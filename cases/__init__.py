"""cases room of the FSI framework (see docs/decisions.md)."""
