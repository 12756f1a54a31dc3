"""Studies: one base case file run with variations, each scene against a reference run
(``python -m coupler study STUDY.toml``; docs/coupler.md, "Studies").

    study = load("cases/tube1d/studies/tolerance.toml")   # validated; raises ConfigError
    table = run(study)                                     # runs or continues; the JSON's content

Modules: ``spec`` (the study file, its scenes, their validation), ``keypath`` (key paths into a
case file), ``execute`` (running and resuming scenes), ``results`` (histories, watch points,
errors on the reference's windows), ``table`` (CSV, JSON, console lines), ``plot`` (run time
against error, Pareto front).
"""

from .execute import run
from .spec import Scene, Study, load

__all__ = ["Scene", "Study", "load", "run"]
