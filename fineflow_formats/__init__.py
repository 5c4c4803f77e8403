"""The file formats fineflow's Python reads and writes (docs/formats.md), one reader and one
writer per format, for the study pipeline (pipeline/), the YADE cases (yade_cases/), the
benchmarks (bench/) and the tests:

- snapshots: the interchange snapshot (reader and writer)
- run_folder: a run folder's JSON files, run.json, case.json and metrics.json (and the JSON
  file style they and the pipeline's study record share): reader and writer
- coefficients: `fineflow case --contact-coefficients` (reader; the core writes it)
- world: the world `fineflow case --initial-world` exports (reader; the core writes it)
- results_db: the results database (reader; `fineflow db ingest` is its writer)

It imports nothing of the project beyond itself, so every Python part can use it: it sits
beside pipeline/ and yade_cases/, and the folder that holds them (the repository, or
PREFIX/share/fineflow) on sys.path finds all three (docs/architecture.md, "Python")."""
