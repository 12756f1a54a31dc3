"""Key paths into a case file's tables: ``"coupling.acceleration.reuse"``,
``"participants.fluid.generator_params.level"``, ``"coupling.convergence[0].limit"``, and
``"coupling.convergence[*].limit"`` (every element of the array).

Setting a path replaces the value at the path as a whole (a table value replaces the table, as
``cases.runner.Replace`` does); missing tables on the way are created, so that a misspelt key
reaches the case-file schema (coupler/schema.py), which names it. An override table of a study
file (``[set]``, ``[reference]``) is read key by key: a key written as a path (quoted, with a
dot or an index) is one override; a plain key holding a table is walked into, so that
``[set] run.end_time = "3 ms"`` (TOML's own dotted keys) sets ``run.end_time`` only.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass

from ..schema import ConfigError

_SEGMENT = re.compile(r"^([^.\[\]\s]+)((?:\[(?:\d+|\*)\])*)$")
_INDEX = re.compile(r"\[(\d+|\*)\]")


@dataclass(frozen=True)
class Override:
    """One key path set to one value; ``source`` says where the study file gives it
    (``set``, ``reference``, ``vary[0].values[2]``), for messages."""

    path: str
    value: object
    source: str

    def error(self, study, msg: str) -> ConfigError:
        return ConfigError(f"{study}: {self.source}: key path {self.path!r}: {msg}")


def steps(path: str) -> list:
    """The steps of a key path: names (str), indices (int) and ``"*"`` (every element);
    ValueError for a malformed path."""
    out: list = []
    for part in path.split("."):
        m = _SEGMENT.match(part)
        if not m:
            raise ValueError(f"{part!r} is not a key (a name, optionally followed by [index] or [*])")
        out.append(m.group(1))
        out += [s if s == "*" else int(s) for s in _INDEX.findall(m.group(2))]
    return out


def short_name(path: str) -> str:
    """The last name of a key path (``coupling.convergence[*].limit`` -> ``limit``)."""
    return [s for s in steps(path) if isinstance(s, str) and s != "*"][-1]


def _shown(done: list) -> str:
    text = ""
    for s in done:
        text += f"[{s}]" if isinstance(s, int) or s == "*" else (f".{s}" if text else s)
    return text or "the case file"


def _addressed(node, step, done: list) -> list:
    """The keys or indices of ``node`` that ``step`` addresses."""
    if isinstance(step, str) and step != "*":
        if not isinstance(node, dict):
            raise ValueError(f"{_shown(done)} is {type(node).__name__} {node!r}, not a table")
        return [step]
    if not isinstance(node, list):
        raise ValueError(f"{_shown(done)} is not an array (it is {type(node).__name__})")
    if step == "*":
        if not node:
            raise ValueError(f"{_shown(done)} is an empty array")
        return list(range(len(node)))
    if not 0 <= step < len(node):
        raise ValueError(f"{_shown(done)} has {len(node)} element(s), no index {step}")
    return [step]


def _assign(node, path_steps: list, value, done: list) -> None:
    step, rest = path_steps[0], path_steps[1:]
    for k in _addressed(node, step, done):
        if not rest:
            node[k] = copy.deepcopy(value)
            continue
        if isinstance(node, dict) and k not in node:
            if not isinstance(rest[0], str) or rest[0] == "*":
                raise ValueError(f"{_shown(done + [k])} does not exist, so it has no elements")
            node[k] = {}
        _assign(node[k], rest, value, done + [k])


def apply(tree: dict, overrides: list[Override], study) -> dict:
    """A copy of ``tree`` with every override set, in order; a path that cannot be set is a
    :class:`ConfigError` naming the study file, where it gives the path, and the path."""
    out = copy.deepcopy(tree)
    for o in overrides:
        try:
            _assign(out, steps(o.path), o.value, [])
        except ValueError as exc:
            raise o.error(study, str(exc)) from None
    return out


def is_path(key: str) -> bool:
    return "." in key or "[" in key


def overrides(table: dict, source: str, prefix: str = "") -> list[Override]:
    """The overrides of a study file's override table (rules in the module docstring)."""
    out = []
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict) and not is_path(key):
            out += overrides(value, source, path)
        else:
            out.append(Override(path, value, source))
    return out
