# Run a fineflow case file in YADE and write the same run folder as `fineflow run`:
#
#   yade -n -x yade_cases/run_case.py CASE.json OUT_DIR [--checkpoint-interval SECONDS] [--fineflow BINARY]
#   yade -n -x yade_cases/run_case.py --resume OUT_DIR [--checkpoint-interval SECONDS] [--fineflow BINARY]
#
# The entry script of the yade_cases package (yade_cases/README.md).
import os
import sys

# under `yade -x`, __file__ is the yade launcher and sys.argv[0] this script
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))

from yade_cases.main import main  # noqa: E402

if __name__ == "__main__":
    code = main(sys.argv)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)  # YADE's interpreter would otherwise stay alive
