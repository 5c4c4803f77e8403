"""The one Python reader and writer of interchange snapshots (docs/formats.md, version 1): the
figures' views, the cross-code tests, the benchmarks and the YADE runner (yade_cases/) use them."""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MAGIC = "# fineflow-snapshot "
COLUMNS = ["id", "species", "radius", "mass", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz"]


class SnapshotError(ValueError):
    pass


@dataclass
class Snapshot:
    header: dict
    data: dict  # column name -> numpy array

    @property
    def species_names(self) -> list[str]:
        return list(self.header.get("species", []))

    def __len__(self):
        return len(self.data["id"])


def read_snapshot(path: Path) -> Snapshot:
    path = Path(path)
    with open(path) as f:
        first = f.readline()
        if not first.startswith(MAGIC):
            raise SnapshotError(f"{path}: line 1 does not start with {MAGIC.strip()!r}")
        try:
            header = json.loads(first[len(MAGIC):])
        except ValueError as e:
            raise SnapshotError(f"{path}: line 1: the header is not JSON ({e})") from None
        if header.get("format") != "fineflow-snapshot" or header.get("version") != 1:
            raise SnapshotError(f"{path}: format {header.get('format')!r} version {header.get('version')!r}; "
                                f"this reader knows fineflow-snapshot version 1")
        columns = f.readline().strip().split(",")
        if columns != COLUMNS:
            raise SnapshotError(f"{path}: line 2: columns {columns}, expected {COLUMNS}")
        rows = np.loadtxt(f, delimiter=",", ndmin=2)
    if rows.size == 0:
        rows = np.zeros((0, len(COLUMNS)))
    data = {name: rows[:, i] for i, name in enumerate(COLUMNS)}
    data["id"] = data["id"].astype(np.int64)
    data["species"] = data["species"].astype(np.int64)
    return Snapshot(header, data)


def snapshot_path(run_dir: str | Path, stage: str) -> Path:
    return Path(run_dir) / "snapshots" / f"{stage}.csv"


def write_snapshot(path: str | Path, header: dict, rows) -> None:
    """Writes an interchange snapshot (docs/formats.md, version 1) atomically: `header` is the
    JSON of line 1 (its format and version are set here), `rows` one sequence per particle in
    COLUMNS order (id and species integers, the rest written to round-trip exactly)."""
    path = str(path)
    header = {"format": "fineflow-snapshot", "version": 1,
              **{k: v for k, v in header.items() if k not in ("format", "version")}}
    lines = ["%d,%d,%s" % (r[0], r[1], ",".join("%.17g" % v for v in r[2:])) for r in rows]
    partial = path + ".partial"
    with open(partial, "w") as f:
        f.write(MAGIC + json.dumps(header, separators=(",", ":")) + "\n")
        f.write(",".join(COLUMNS) + "\n" + "\n".join(lines) + "\n")
    os.replace(partial, path)
