"""Two versions of yade_cases/ timed alternately on one workload by bench/yade_paper.py, on one
cpu, so that both see the same machine load:

    /usr/bin/python3 bench/yade_paper_ab.py A_DIR B_DIR --rounds N [--cpu K] -- CASE.json STEPS [options]

A_DIR and B_DIR are repositories (or copies holding yade_cases/ and fineflow_formats/); everything after
`--` goes to bench/yade_paper.py (e.g. --start SNAPSHOT.csv --warmup 50 --cache DIR). Each round
runs A then B (odd rounds) or B then A (even rounds), pinned with taskset to cpu K (default 1).
Prints one line per run and then, per version, the median particle-steps per second of wall
and of CPU time, and the median of the per-round ratios B/A; the last line is
    YADE_PAPER_AB {"a", "b", "rounds", "median_wall", "median_cpu", "median_ratio_wall", "median_ratio_cpu", "runs"}
"""
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def run(source, cpu, args):
    command = ["taskset", "-c", str(cpu), "yade", "-n", "-j", "1", "-x", os.path.join(HERE, "yade_paper.py")] + \
        args + ["--source", source]
    p = subprocess.run(command, capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    lines = [l for l in p.stdout.splitlines() if l.startswith("YADE_PAPER_BENCH ")]
    if p.returncode != 0 or not lines:
        sys.exit("yade_paper_ab.py: the benchmark failed for %s:\n%s" % (source, p.stderr[-3000:]))
    return json.loads(lines[-1].split(" ", 1)[1])


def main(argv):
    if "--" not in argv:
        sys.exit(__doc__)
    k = argv.index("--")
    mine, bench = argv[1:k], argv[k + 1:]
    cpu, rounds = 1, 3
    if "--cpu" in mine:
        i = mine.index("--cpu")
        cpu = int(mine[i + 1])
        del mine[i:i + 2]
    if "--rounds" in mine:
        i = mine.index("--rounds")
        rounds = int(mine[i + 1])
        del mine[i:i + 2]
    if len(mine) != 2 or rounds < 1:
        sys.exit(__doc__)
    sources = {"a": os.path.abspath(mine[0]), "b": os.path.abspath(mine[1])}
    runs = []
    for r in range(rounds):
        order = ("a", "b") if r % 2 == 0 else ("b", "a")
        got = {}
        for v in order:
            res = run(sources[v], cpu, bench)
            got[v] = res
            runs.append(dict(round=r, version=v, wall=res["particle_steps_per_second"],
                             cpu=res["particle_steps_per_cpu_second"]))
            print("round %d %s: %.4g particle-steps/s (wall), %.4g (cpu), %d real interactions at the end"
                  % (r, v, res["particle_steps_per_second"], res["particle_steps_per_cpu_second"],
                     res["real_interactions"]), flush=True)
    out = dict(a=sources["a"], b=sources["b"], rounds=rounds, runs=runs, cpu_pinned=cpu, workload=bench)
    for key in ("wall", "cpu"):
        out["median_" + key] = {v: statistics.median(x[key] for x in runs if x["version"] == v) for v in "ab"}
        ratios = [next(x[key] for x in runs if x["round"] == r and x["version"] == "b") /
                  next(x[key] for x in runs if x["round"] == r and x["version"] == "a") for r in range(rounds)]
        out["median_ratio_" + key] = statistics.median(ratios)
        out["ratios_" + key] = ratios
        print("%s: median A %.4g, B %.4g particle-steps/s; B/A per round %s, median %.3g"
              % (key, out["median_" + key]["a"], out["median_" + key]["b"],
                 " ".join("%.3g" % x for x in ratios), out["median_ratio_" + key]))
    print("YADE_PAPER_AB " + json.dumps(out))


if __name__ == "__main__":
    main(sys.argv)
