"""Participant types this room provides to case files (see coupler/plugins.py); their tables
are declared in fluid_openfoam/config.py."""

PARTICIPANT_TYPES = {
    "openfoam": "fluid_openfoam.participant:OpenFOAMParticipant",
}

PARTICIPANT_SCHEMAS = {
    "openfoam": "fluid_openfoam.config:SCHEMA",
}
