"""Checks of the OpenFOAM participant's table that need more than its keys: run by the schema
(fluid_openfoam/config.py) at validation, before any case is generated or any folder removed.

- the generator's parameters against its signature (and, for a generator that passes ``**kw``
  on, against :class:`~fluid_openfoam.case_setup.FluidCase`'s fields): an unknown name or a value
  of the wrong type is an error naming it, not a TypeError from deep inside the generator;
- the link's address: a Unix socket path within 107 bytes; TCP on a named interface, loopback
  unless ``allow_remote`` (fluid_openfoam/protocol.py);
- work_dir can be written (a file is created in it, or in its nearest existing parent, and
  removed);
- a case without a generator that already exists: the patches its fsiSocketCoupler dictionary
  couples and monitors exist in its mesh (constant/polyMesh/boundary).
"""

from __future__ import annotations

import dataclasses
import inspect
import os
import re
import tempfile
from pathlib import Path

from coupler.schema import Where

from .case_setup import FluidCase, coupler_block
from .protocol import check_address

# generator arguments the participant sets itself, and where the case file gives them
SET_BY_PARTICIPANT = {"work_dir": "participants.<name>.work_dir", "dt": "[run] dt",
                      "n_procs": "participants.<name>.n_procs", "moving": "participants.<name>.moving"}


def _accepted(params: dict) -> dict[str, object]:
    """Parameter name -> default (inspect.Parameter.empty: none) the generator accepts by name;
    a generator with ``**kw`` passes them on to FluidCase, whose fields are added."""
    named = {n: q.default for n, q in params.items()
             if q.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)}
    if any(q.kind is inspect.Parameter.VAR_KEYWORD for q in params.values()):
        for f in dataclasses.fields(FluidCase):   # those without a default the generator sets
            if f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING:
                named.setdefault(f.name, None if f.default is dataclasses.MISSING else f.default)
    return named


def _type_error(value, default) -> str:
    """Why ``value`` cannot stand where ``default`` does ('' if it can): a bool, number or
    string default wants the same kind (an int for a float is fine)."""
    if default is None or default is inspect.Parameter.empty or not isinstance(default, (bool, int, float, str)):
        return ""
    want = bool if isinstance(default, bool) else (int, float) if isinstance(default, (int, float)) else str
    if isinstance(value, want) and not (isinstance(value, bool) and want != bool):
        return ""
    return f"{value!r} is a {type(value).__name__}, the default {default!r} a {type(default).__name__}"


def generator_params(target: str, params: dict, given: dict, where: Where) -> None:
    """Every key of generator_params is a parameter the generator takes, of the right kind."""
    accepted = _accepted(params)
    for key, value in given.items():
        if key in SET_BY_PARTICIPANT:
            raise where.at(key).err(f"set by the participant: give it as {SET_BY_PARTICIPANT[key]}")
        if key not in accepted:
            names = sorted(k for k in accepted if k not in SET_BY_PARTICIPANT and k != "motion")
            raise where.at(key).err(f"not a parameter of generator {target!r}; it takes: {', '.join(names)}")
        why = _type_error(value, accepted[key])
        if why:
            raise where.at(key).err(why)


def address(values: dict, where: Where) -> None:
    """A given address can be listened on as the table means it."""
    if values["address"]:
        why = check_address(values["address"], values["allow_remote"])
        if why:
            raise where.at("address").err(why)


def work_dir(values: dict, where: Where) -> None:
    """work_dir (or its nearest existing parent, where it would be made) can be written."""
    d = Path(values["work_dir"]).resolve()
    probe = d
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise where.at("work_dir").err(f"{probe} is not a folder")
    try:
        fd, name = tempfile.mkstemp(dir=probe, prefix=".fsi-write-check-")
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise where.at("work_dir").err(f"{d} cannot be written ({probe}: {exc.strerror})") from None


def boundary_names(path: Path) -> list[str]:
    """The patch names of a constant/polyMesh/boundary file."""
    text = re.sub(r"//[^\n]*|/\*.*?\*/", " ", Path(path).read_text(errors="replace"), flags=re.S)
    text = text[text.index("}", text.index("FoamFile")) + 1:] if "FoamFile" in text else text
    tokens = re.findall(r"[{}()]|[^\s{}();]+", text)
    names, depth = [], 0
    for i, tok in enumerate(tokens):
        if tok in "({":
            depth += 1
        elif tok in ")}":
            depth -= 1
        elif depth == 1 and i + 1 < len(tokens) and tokens[i + 1] == "{":
            names.append(tok)
    return names


def coupled_names(control_dict: Path) -> dict[str, list[str]]:
    """The fsiSocketCoupler dictionary's patches and monitorPatches lists."""
    lines = control_dict.read_text().splitlines()
    start, end = coupler_block(lines)
    block = "\n".join(lines[start:end + 1])
    out = {}
    for key in ("patches", "monitorPatches"):
        m = re.search(rf"^\s*{key}\s*\(([^)]*)\)\s*;", block, re.M)
        out[key] = m.group(1).split() if m else []
    return out


def mesh_patches(values: dict, where: Where) -> None:
    """A case without a generator: the patches it couples and monitors are in its mesh."""
    d = Path(values["work_dir"])
    control, boundary = d / "system" / "controlDict", d / "constant" / "polyMesh" / "boundary"
    if values["generator"] or not control.is_file() or not boundary.is_file():
        return
    try:
        wanted = coupled_names(control)
    except ValueError as exc:
        raise where.at("work_dir").err(f"{control}: {exc}") from None
    have = boundary_names(boundary)
    for key, names in wanted.items():
        bad = [n for n in names if n not in have]
        if bad:
            raise where.at("work_dir").err(f"{control}: fsiSocketCoupler {key} {bad} are not patches of "
                                           f"the mesh ({boundary}: {', '.join(have)})")
