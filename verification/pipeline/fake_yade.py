#!/usr/bin/python3
"""A fake `yade` for the pipeline tests: `fake_yade.py -n -x run_case.py CASE OUT` runs the fake
fineflow solver (fake_fineflow.py) with solver "yade", so compare has two solvers' rows.
FAKE_YADE_SHIFT, when set, is passed on as FAKE_SHIFT (a disagreement to find)."""
import os
import sys
from pathlib import Path

args = sys.argv[1:]
assert args[:2] == ["-n", "-x"] and len(args) == 5, f"unexpected yade arguments {args}"
env = dict(os.environ, FAKE_SOLVER="yade", FAKE_SHIFT=os.environ.get("FAKE_YADE_SHIFT", "0"))
fake = str(Path(__file__).with_name("fake_fineflow.py"))
os.execve(fake, [fake, "run", args[3], "--out", args[4], "--threads", "1"], env)
