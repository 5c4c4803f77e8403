#!/bin/bash
# One task of a study's Slurm job array (pipeline/slurm.py, docs/cluster.md).
#
#   slurm_job.sh TASKS FINEFLOW YADE RUN_CASE CHECKPOINT_INTERVAL
#
# Line SLURM_ARRAY_TASK_ID + 1 of TASKS (tab-separated: solver, case file, run folder, console
# log) is run into its run folder, then measured by `fineflow metrics`. A folder an earlier
# attempt left with a checkpoint (the task was preempted and requeued, or ran out of time and
# was submitted again) is resumed from it instead of started over. The database is not touched
# here: the submitting side ingests the run folder once this task has ended.
set -u
tasks=$1 fineflow=$2 yade=$3 run_case=$4 interval=$5

say() { echo "slurm_job: $(date -u +%Y-%m-%dT%H:%M:%SZ) $*"; }

line=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$tasks")
IFS=$'\t' read -r solver case_file run_dir log <<< "$line"
if [ -z "${log:-}" ]; then
  say "error: $tasks has no task $SLURM_ARRAY_TASK_ID"
  exit 2
fi
threads=${SLURM_CPUS_PER_TASK:-1}
say "job ${SLURM_JOB_ID:-?} (array ${SLURM_ARRAY_JOB_ID:-?} task $SLURM_ARRAY_TASK_ID, restart ${SLURM_RESTART_COUNT:-0}) on $(hostname), $threads cpu(s): $solver $case_file -> $run_dir"
mkdir -p "$(dirname "$run_dir")"

case $solver in
  core)
    if [ -f "$run_dir/checkpoint.json" ]; then
      say "resuming from $run_dir/checkpoint.json"
      "$fineflow" run --resume "$run_dir" --threads "$threads" --checkpoint-interval "$interval" >> "$log" 2>&1
    else
      rm -rf "$run_dir"
      "$fineflow" run "$case_file" --out "$run_dir" --threads "$threads" --checkpoint-interval "$interval" >> "$log" 2>&1
    fi
    rc=$?
    ;;
  yade)
    export OMP_NUM_THREADS=$threads FINEFLOW_BINARY=$fineflow
    if [ -f "$run_dir/checkpoint.json" ]; then
      say "resuming from $run_dir/checkpoint.json"
      "$yade" -n -x "$run_case" --resume "$run_dir" --checkpoint-interval "$interval" >> "$log" 2>&1
    else
      rm -rf "$run_dir"
      "$yade" -n -x "$run_case" "$case_file" "$run_dir" --checkpoint-interval "$interval" >> "$log" 2>&1
    fi
    rc=$?
    ;;
  *)
    say "error: unknown solver '$solver'"
    exit 2
    ;;
esac

if [ "$rc" -ne 0 ]; then
  say "the $solver run exited $rc (console output: $log)"
  exit "$rc"
fi
"$fineflow" metrics "$run_dir" >> "$log" 2>&1
rc=$?
[ "$rc" -eq 0 ] || say "fineflow metrics exited $rc (console output: $log)"
say "done, exit $rc"
exit "$rc"
