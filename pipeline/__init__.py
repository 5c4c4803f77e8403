"""fineflow pipeline: the paper study from one command (sweeps -> case files -> runs -> SQLite
-> figures and report), drift across code versions and the core/YADE comparison.

Run from the repository root as ``/usr/bin/python3 -m pipeline ...`` (docs/pipeline.md)."""
