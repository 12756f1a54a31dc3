"""``python -m coupler report RUN_DIR``: what a run's coupling did, from its files alone.

Reads ``history.h5`` (coupler/history.py), the watch-point CSVs (``watch_*.csv``,
coupler/observers.py ``WatchPoint``) and ``run.json`` (coupler/run_dir.py) of a run directory;
prints a summary (:mod:`.summary`) and writes a one-page PNG (:mod:`.figure`). A run that
stopped early (interrupted, failed, killed) is reported up to its last accepted window in the
history, with how it ended.
"""

from .data import RunData, load
from .figure import figure
from .summary import format_summary, summarize

__all__ = ["RunData", "load", "summarize", "format_summary", "figure"]
