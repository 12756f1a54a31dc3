"""Participant type names of this room, for the coupler's case files (coupler/plugins.py):
``[participants.solid] type = "fenicsx-wall"``. Strings only: reading this imports nothing.
The schema of the table lives in solid_fenicsx/config.py, which imports no dolfinx, so that
``python -m coupler validate`` checks the solid's table without loading the solver."""

PARTICIPANT_TYPES = {
    "fenicsx-wall": "solid_fenicsx.participant:FenicsxWallParticipant",
}

PARTICIPANT_SCHEMAS = {
    "fenicsx-wall": "solid_fenicsx.config:SCHEMA",
}
