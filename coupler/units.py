"""Quantities in case files: a number (SI) or a string "<number> <unit>" ("0.1 ms", "5 mm").

Only units of the expected dimension are accepted, so "dt = '1 mm'" is an error that names the
key. The tables are deliberately small: SI, its decimal prefixes in common use, and mmHg.
"""

from __future__ import annotations

import re

UNITS = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "min": 60.0, "h": 3600.0},
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6},
    "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "bar": 1e5, "mmHg": 133.322387415},
    "density": {"kg/m^3": 1.0, "kg/m3": 1.0, "g/cm^3": 1e3, "g/cm3": 1e3},
    "velocity": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3},
    "force": {"N": 1.0, "kN": 1e3, "mN": 1e-3},
    "dimensionless": {"": 1.0},
}

_NUM = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*$")


class UnitError(ValueError):
    pass


def quantity(value, dimension: str) -> float:
    """``value`` (number or "<number> <unit>") in SI units of ``dimension``."""
    if isinstance(value, bool):
        raise UnitError(f"expected a {dimension} (number or '<number> <unit>'), got a boolean")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise UnitError(f"expected a {dimension} (number or '<number> <unit>'), got {type(value).__name__}")
    m = _NUM.match(value)
    if not m:
        raise UnitError(f"cannot read {value!r} as '<number> <unit>'")
    num, unit = float(m.group(1)), m.group(2)
    table = UNITS[dimension]
    if not unit and "" not in table:
        raise UnitError(f"{value!r} is a string without a unit: give a number (SI) or '<number> <unit>' "
                        f"with a {dimension} unit ({', '.join(table)})")
    if unit not in table:
        raise UnitError(
            f"unit {unit!r} is not a {dimension} unit (use one of: {', '.join(u for u in table if u) or 'none'})"
        )
    return num * table[unit]
