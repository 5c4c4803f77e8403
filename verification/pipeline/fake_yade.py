#!/usr/bin/python3
"""A fake `yade` for the pipeline tests: `fake_yade.py -n -x run_case.py CASE OUT` runs the fake
fineflow solver (fake_fineflow.py) with solver "yade", so compare has two solvers' rows, and
`fake_yade.py -n -x run_case.py --resume OUT` resumes its run as `fake_fineflow.py run --resume`.
FAKE_YADE_SHIFT, when set, is passed on as FAKE_SHIFT (a disagreement to find);
FAKE_YADE_CODE_VERSION, when set, is the code_version its run.json records (run_case.py records
`git describe` with git's default hash abbreviation, the core 12 digits)."""
import os
import sys
from pathlib import Path

args = sys.argv[1:]
assert args[:2] == ["-n", "-x"] and len(args) == 5, f"unexpected yade arguments {args}"
# run_case.py must ask the pipeline's own fineflow for the case id (else the two solvers' runs
# of a case could carry different ids and never pair)
if not os.environ.get("FINEFLOW_BINARY"):
    sys.exit("fake yade: FINEFLOW_BINARY is not set by the pipeline")
env = dict(os.environ, FAKE_SOLVER="yade", FAKE_SHIFT=os.environ.get("FAKE_YADE_SHIFT", "0"))
if os.environ.get("FAKE_YADE_CODE_VERSION"):
    env["FAKE_CODE_VERSION"] = os.environ["FAKE_YADE_CODE_VERSION"]
fake = str(Path(__file__).with_name("fake_fineflow.py"))
if args[3] == "--resume":
    os.execve(fake, [fake, "run", "--resume", args[4], "--threads", "1"], env)
os.execve(fake, [fake, "run", args[3], "--out", args[4], "--threads", "1"], env)
