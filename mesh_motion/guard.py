"""Mesh-quality guard: per coupling window, the worst cell volume ratio V/V^0 (the inverse of the
seed's distortion Phi~, seed 001 Eq. 26), cell determinant, non-orthogonality and skewness,
checked against the case file's thresholds.

The metrics are computed inside OpenFOAM by the ``fsiMeshQuality`` function object of
libfsiMeshMotion.so after every mesh motion (before that time step's flow solve) and appended, one
line per motion, to ``<case>/postProcessing/fsiMeshQuality.dat``; the guard reads only the lines
added since its last call (it keeps the file offset), so a check costs microseconds. With
``abort true`` in the function object OpenFOAM itself stops right after a bad motion, before the
flow equations see the mesh; the guard then turns the breach line into a
:class:`MeshQualityError` that names the window and the worst cell. Windows written before stay
on disk (the coupler writes a window only after it was accepted).
"""

from __future__ import annotations

from pathlib import Path

from .settings import Quality

DAT = Path("postProcessing") / "fsiMeshQuality.dat"


class MeshQualityError(RuntimeError):
    """The mesh of a window breached a quality threshold (or has inverted cells)."""

    def __init__(self, message: str, window: int | None, row: dict):
        super().__init__(message)
        self.window = window
        self.row = row


_INT = {"timeIndex", "vrProc", "vrCell", "detProc", "detCell", "noProc", "noCell", "skProc",
        "skCell", "nInverted"}
_STR = {"event", "status"}


def parse_lines(lines: list[str], header: list[str]) -> list[dict]:
    rows = []
    for ln in lines:
        if not ln.strip() or ln.startswith("#"):
            continue
        parts = ln.split()
        if len(parts) != len(header):
            continue  # a line being written
        rows.append({k: (v if k in _STR else int(v) if k in _INT else float(v))
                     for k, v in zip(header, parts)})
    return rows


def read_quality(case_dir: Path) -> list[dict]:
    """All rows of a case's fsiMeshQuality.dat (one per mesh motion, plus one at start)."""
    text = (Path(case_dir) / DAT).read_text().splitlines()
    header = next(ln.split() for ln in text if ln.startswith("time "))
    return parse_lines([ln for ln in text if not ln.startswith("time ")], header)


def breaches(row: dict, q: Quality) -> list[str]:
    """The thresholds a row breaks, as readable strings (inverted cells always count)."""
    out = []
    if row["nInverted"] > 0:
        out.append(f"{row['nInverted']} inverted cell(s) (V <= 0)")
    if q.min_volume_ratio is not None and row["minVolRatio"] < q.min_volume_ratio:
        out.append(f"min volume ratio {row['minVolRatio']:.4g} < {q.min_volume_ratio:g}")
    if q.min_determinant is not None and row["minDet"] < q.min_determinant:
        out.append(f"min cell determinant {row['minDet']:.4g} < {q.min_determinant:g}")
    if q.max_non_orthogonality is not None and row["maxNonOrtho"] > q.max_non_orthogonality:
        out.append(f"max non-orthogonality {row['maxNonOrtho']:.4g} deg > {q.max_non_orthogonality:g}")
    if q.max_skewness is not None and row["maxSkew"] > q.max_skewness:
        out.append(f"max skewness {row['maxSkew']:.4g} > {q.max_skewness:g}")
    return out


def worst_cell(row: dict, what: str) -> str:
    pre = {"volume": "vr", "determinant": "det", "nonOrtho": "no", "skewness": "sk"}[what]
    return (f"cell {row[pre + 'Cell']} on rank {row[pre + 'Proc']} at "
            f"({row[pre + 'X']:.6g} {row[pre + 'Y']:.6g} {row[pre + 'Z']:.6g})")


def metrics(row: dict) -> dict:
    """The per-window numbers for a coupling history."""
    return {"min_volume_ratio": row["minVolRatio"], "min_determinant": row["minDet"],
            "max_non_orthogonality": row["maxNonOrtho"], "max_skewness": row["maxSkew"],
            "n_inverted": row["nInverted"]}


def _culprit(row: dict, q: Quality) -> str:
    if row["nInverted"] > 0 or (q.min_volume_ratio is not None and row["minVolRatio"] < q.min_volume_ratio):
        return worst_cell(row, "volume")
    if q.min_determinant is not None and row["minDet"] < q.min_determinant:
        return worst_cell(row, "determinant")
    if q.max_non_orthogonality is not None and row["maxNonOrtho"] > q.max_non_orthogonality:
        return worst_cell(row, "nonOrtho") + " (owner of the worst face; centre is the face's)"
    return worst_cell(row, "skewness") + " (owner of the worst face; centre is the face's)"


class MeshQualityGuard:
    """Reads the new fsiMeshQuality lines of one case after each window and checks them.

    ``check(window)`` returns the metrics of the window's last mesh motion (the accepted
    iterate; implicit coupling moves the mesh once per iteration) for the coupling history, or
    raises :class:`MeshQualityError` naming the window and the worst cell.
    """

    def __init__(self, case_dir: Path, quality: Quality):
        self.path = Path(case_dir) / DAT
        self.quality = quality
        self._offset = 0
        self._header: list[str] | None = None

    def _new_rows(self) -> list[dict]:
        if not self.path.exists():
            return []
        with open(self.path) as fh:
            fh.seek(self._offset)
            chunk = fh.read()
        end = chunk.rfind("\n") + 1
        self._offset += len(chunk[:end].encode())
        lines = chunk[:end].splitlines()
        for ln in lines:
            if ln.startswith("time "):
                self._header = ln.split()
        if self._header is None:
            return []
        return parse_lines([ln for ln in lines if not ln.startswith("time ")], self._header)

    def check(self, window: int) -> dict | None:
        rows = [r for r in self._new_rows() if r["event"] == "motion"]
        if not rows:
            return None
        # every motion of the window must be acceptable, report on the worst (first bad) one
        for row in rows:
            bad = breaches(row, self.quality)
            if bad:
                raise MeshQualityError(
                    f"mesh quality guard: window {window} (t = {row['time']:g}): " + "; ".join(bad)
                    + f"; worst cell: {_culprit(row, self.quality)}", window, row)
        return {"window": window, **metrics(rows[-1])}
