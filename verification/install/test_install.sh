#!/bin/sh
# Installs the build into a temporary prefix and uses it from there: the installed binary
# reports its version, finds the shipped size tables (a powder case validates), runs a scene
# case, and the installed pipeline and YADE cases are where the prefix says; the installed
# fineflow-study runs a smoke sweep (the escape test) from an empty folder outside both trees,
# into that folder.
# usage: test_install.sh BUILD_DIR
set -eu
build=$1
prefix=$(mktemp -d)
work=$(mktemp -d)
trap 'rm -rf "$prefix" "$work"' EXIT
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
unset FINEFLOW_DATA || true
cd "$work"  # nothing from the source or build tree on the way
ff="$prefix/bin/fineflow"
"$ff" --version | grep -q .
# the tables come from PREFIX/share/fineflow/data: a table only the prefix holds is found by name
test -f "$prefix/share/fineflow/data/psd/baseline.csv"
cp "$prefix/share/fineflow/data/psd/fines.csv" "$prefix/share/fineflow/data/psd/only_installed.csv"
echo '{"case_type": "adhesion", "mode": "escape", "scale": "smoke",
       "powders": {"coarse": {"psd": "only_installed"}}}' > escape.json
"$ff" case escape.json > escape.out
grep -q '"name":"only_installed"' escape.out
cat > scene.json <<'CASE'
{"case_type": "scene",
 "domain": {"lo": [0, 0, 0], "hi": ["400 um", "400 um", "400 um"], "periodic": [false, true, false]},
 "duration": "0.05 ms",
 "particles": [{"radius": "20 um", "position": ["100 um", "100 um", "25 um"]}],
 "walls": [{"type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}]}
CASE
"$ff" run scene.json --out run > run.log
grep -q '"status": "completed"' run/run.json
test -f run/snapshots/final.csv
# the study pipeline and the YADE cases, installed beside the binary
test -f "$prefix/share/fineflow/pipeline/__main__.py"
test -f "$prefix/share/fineflow/yade_cases/README.md"
test -f "$prefix/share/fineflow/fineflow_formats/snapshots.py"
PYTHONPATH="$prefix/share/fineflow" PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 -c \
  "import pipeline, fineflow_formats.results_db as r, sys; sys.exit(0 if pipeline.__file__.startswith('$prefix') and r.__file__.startswith('$prefix') else 1)"
# the study from an empty folder, by the installed command alone (its default binary: PREFIX/bin)
mkdir "$work/empty"
cd "$work/empty"
env -u PYTHONPATH "$prefix/bin/fineflow-study" study paper --scale smoke --seeds 1 --only escape --workers 1 \
  --threads 1 --progress-seconds 5 > study.log 2>&1 || { cat study.log; exit 1; }
test -f fineflow.db && test -f report/index.html && test -f runs/escape-smoke/core/metrics.json
grep -q '"status": "done"' runs/studies/paper-smoke.json
"$prefix/bin/fineflow-study" status | grep -q "1 done, 0 failed, 0 running, 0 left of 1 jobs"
echo "installed and used from $prefix"
