"""Grouping runs into points: the cases that differ only in their seed."""
from __future__ import annotations

import json

from .db import Run


def point_key(run: Run) -> str:
    """The canonical case without its seed and name: one key per sweep point."""
    canon = {k: v for k, v in run.canonical.items() if k not in ("seed",)}
    return json.dumps(canon, sort_keys=True)


def point_label(run: Run) -> str:
    name = run.case_name or run.case_type
    return f"{name} ({run.scale})" if run.scale else name
