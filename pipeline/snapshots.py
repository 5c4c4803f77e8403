"""Reading interchange snapshots (docs/formats.md, version 1) for the figures' views."""
from __future__ import annotations

import json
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
