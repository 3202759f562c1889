"""A run's record: the recorded outputs on the macro grid, status and metadata, on disk.

:func:`write_results` writes ``results.parquet`` (pyarrow; the metadata is stored in
the Parquet schema under the key ``drillcosim``), ``results.csv`` (first column
``time``, then one column per ``component.variable``, as FMI tools read it; floats in
shortest round-trip form) and ``metadata.json`` (the same metadata, for people).
A failed run is written the same way, with the rows it completed and its status.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

_META_KEY = b"drillcosim"


@dataclass
class RunResult:
    """Recorded outputs at t_k = t0 + k h (k = 0 .. len(time) - 1), status and metadata.

    ``status`` is "ok" or "failed"; ``message`` says what failed (component, FMI call,
    time, the component's log).  ``timing`` maps component -> seconds spent in
    doStep / get / set calls (plus "total" wall time of the stepping loop).
    """

    time: np.ndarray
    values: dict[str, np.ndarray]
    status: str = "ok"
    message: str = ""
    metadata: dict[str, Any] = field(default_factory=dict)
    timing: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def meta(self) -> dict[str, Any]:
        """Everything but the arrays, as plain data."""
        return dict(self.metadata, status=self.status, message=self.message, timing=self.timing)


def write_results(result: RunResult, out_dir) -> dict[str, Path]:
    """Write the Parquet, CSV and JSON files of ``result`` into ``out_dir``; return their paths."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    meta = json.dumps(result.meta(), indent=2, default=str)
    columns = {"time": np.asarray(result.time, dtype=float), **result.values}
    table = pa.table(columns).replace_schema_metadata({_META_KEY: meta.encode()})
    paths = dict(parquet=out / "results.parquet", csv=out / "results.csv", json=out / "metadata.json")
    pq.write_table(table, paths["parquet"])
    with open(paths["csv"], "w") as f:
        f.write(",".join(f'"{name}"' for name in columns) + "\n")
        for row in zip(*(np.asarray(c).tolist() for c in columns.values())):
            f.write(",".join(repr(v) if isinstance(v, float) else str(int(v)) for v in row) + "\n")
    paths["json"].write_text(meta + "\n")
    return paths


def read_results(path) -> RunResult:
    """Read a run written by :func:`write_results` (its folder or its Parquet file)."""
    import pyarrow.parquet as pq

    path = Path(path)
    if path.is_dir():
        path = path / "results.parquet"
    table = pq.read_table(path)
    meta = json.loads(table.schema.metadata[_META_KEY])
    columns = {name: table.column(name).to_numpy() for name in table.column_names}
    time = columns.pop("time")
    return RunResult(time=time, values=columns, status=meta.pop("status"), message=meta.pop("message"),
                     timing=meta.pop("timing"), metadata=meta)
