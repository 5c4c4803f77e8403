"""The fineflow cases in YADE (yade_cases/README.md). Modules, in the order a run uses them:

- export: the core's validation and export of a case (`fineflow case --initial-world`), read back
- scene: the exported world built in YADE, its walls' removal and motion, stepping
- paper: the `paper` profile's engines (per-contact coefficients from the core, dashpots, vdW)
- run_folder: run.json, snapshots and series.csv, as `fineflow run` writes them
- checkpoint: checkpoints at segment boundaries and the resume from them
- runners: one runner per case type, mirroring core/cases/
- main: the command line of run_case.py

Imported only under YADE (`yade -n -x yade_cases/run_case.py ...`)."""
