"""The command words of the fluid link are the same on both sides: fluid_openfoam/commands.py
(the coupler) and fluid_openfoam/adapter/fsiCommands.H (the adapter), read from the header's
text, so no OpenFOAM is needed."""

from __future__ import annotations

import re
from pathlib import Path

from fluid_openfoam import commands

HEADER = Path(commands.__file__).parent / "adapter" / "fsiCommands.H"


def header_words() -> dict[str, str]:
    text = HEADER.read_text()
    return dict(re.findall(r'constexpr\s+const\s+char\s*\*\s*(\w+)\s*=\s*"([^"]*)"\s*;', text))


def python_words() -> dict[str, str]:
    return {k: v for k, v in vars(commands).items() if k.isupper() and isinstance(v, str)}


def test_both_sides_know_the_same_words():
    assert header_words() == python_words()


def test_every_constant_is_its_own_word():
    # a word is spelt as it is named, so a grep for SAVE finds both ends of the link
    assert all(name == word for name, word in python_words().items())
    assert len(set(python_words().values())) == len(python_words())


def test_same_protocol_version():
    m = re.search(r"constexpr\s+int\s+protocolVersion\s*=\s*(\d+)\s*;", HEADER.read_text())
    assert m is not None and int(m.group(1)) == commands.PROTOCOL_VERSION
