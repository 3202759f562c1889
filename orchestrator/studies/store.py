"""The results store of a study: a folder of Parquet files, one row per run.

Layout::

    STORE/study.json            the study specification (StudySpec.to_dict)
    STORE/runs/<key>.parquet    one row per run, keyed by the hash of its parameter set
    STORE/series/<key>.parquet  the kept time series of that run (if the spec asks)

Every file is written to a hidden temporary name in the same folder and renamed into
place (``os.replace`` is atomic on POSIX), the series before the row, so a study killed
at any moment leaves only complete runs; hidden leftovers are ignored by readers
(pyarrow skips names starting with '.') and removed on the next open.  ``runs/`` is a
Parquet dataset: ``pandas.read_parquet(STORE / "runs")`` reads it too.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd

from drillcosim.studies.spec import StudySpec, parse_spec


def _atomic_write(path: Path, write) -> None:
    # hidden, and not ending in .parquet: a leftover of a killed write never counts as a run
    tmp = path.with_name(f".tmp-{os.getpid()}-{path.name}.part")
    write(tmp)
    os.replace(tmp, path)


class Store:
    """A study's results folder (see the module doc)."""

    def __init__(self, path):
        self.path = Path(path)
        self.runs = self.path / "runs"
        self.series_dir = self.path / "series"
        for d in (self.runs, self.series_dir):
            d.mkdir(parents=True, exist_ok=True)
            for leftover in d.glob(".tmp-*"):
                leftover.unlink(missing_ok=True)

    def write_spec(self, spec: StudySpec) -> None:
        text = json.dumps(spec.to_dict(), indent=2, default=repr) + "\n"
        _atomic_write(self.path / "study.json", lambda p: p.write_text(text))

    def spec(self) -> StudySpec:
        """The study specification the store was written for."""
        data = json.loads((self.path / "study.json").read_text())
        return parse_spec(data, source=str(self.path / "study.json"))

    def keys(self) -> set[str]:
        """Keys of the runs stored."""
        return {p.stem for p in self.runs.glob("*.parquet")}

    def write_run(self, row: dict, series: pd.DataFrame | None = None) -> None:
        """Store one run (its series first, then its row), each atomically."""
        key = row["key"]
        if series is not None:
            _atomic_write(self.series_dir / f"{key}.parquet", lambda p: series.to_parquet(p, index=False))
        frame = pd.DataFrame([row])
        _atomic_write(self.runs / f"{key}.parquet", lambda p: frame.to_parquet(p, index=False))

    def read_runs(self) -> pd.DataFrame:
        """All stored runs, one row each, sorted by grid index."""
        files = sorted(self.runs.glob("*.parquet"))
        if not files:
            return pd.DataFrame()
        df = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
        return df.sort_values(["index", "key"], ignore_index=True)

    def series(self, key: str) -> pd.DataFrame | None:
        path = self.series_dir / f"{key}.parquet"
        return pd.read_parquet(path) if path.exists() else None

    def results(self, spec: StudySpec | None = None) -> pd.DataFrame:
        """The study's view: one row per grid point of ``spec`` (default: the stored spec)
        that has a stored run, with the point's axis values as columns and the run's row."""
        spec = spec or self.spec()
        runs = self.read_runs()
        if runs.empty:
            return runs
        by_key = runs.drop(columns=["index", "point"]).set_index("key")
        rows = []
        for task in spec.tasks():
            if task.key in by_key.index:
                rows.append({**spec.fixed, **task.point, "grid_index": task.index,
                             "key": task.key, **by_key.loc[task.key].to_dict()})
        return pd.DataFrame(rows)
