"""Shared fixtures of the pipeline tests (ctest label `pipeline`)."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
FAKE = HERE / "fake_fineflow.py"
FAKE_YADE = HERE / "fake_yade.py"
sys.path.insert(0, str(REPO))


def _binary() -> Path:
    return Path(os.environ.get("FINEFLOW_BINARY", REPO / "build" / "release" / "fineflow"))


@pytest.fixture(scope="session")
def fineflow() -> Path:
    """The real fineflow binary; the tests need its `case` and `db` subcommands."""
    path = _binary()
    if not path.exists():
        pytest.fail(f"{path}: no fineflow binary (build it, or set FINEFLOW_BINARY)")
    for sub in (["case", "--help"], ["db", "ingest", "--help"]):
        if subprocess.run([str(path)] + sub, capture_output=True).returncode != 0:
            pytest.fail(f"{path} has no `{' '.join(sub[:-1])}` subcommand")
    return path


def pipeline(args, cwd: Path, env: dict | None = None, check_rc: int | None = None, timeout: float = 300):
    """Run `/usr/bin/python3 -m pipeline ARGS` from the repository root; returns the result."""
    full_env = dict(os.environ, PYTHONPATH=str(REPO))
    full_env.update(env or {})
    done = subprocess.run(["/usr/bin/python3", "-m", "pipeline"] + [str(a) for a in args], cwd=cwd, env=full_env,
                          capture_output=True, text=True, timeout=timeout)
    if check_rc is not None:
        assert done.returncode == check_rc, f"exit {done.returncode}\nstdout:\n{done.stdout}\nstderr:\n{done.stderr}"
    return done


def fake_env(fineflow: Path, tmp: Path, version: str = "fake-v1", **extra) -> dict:
    env = {"FAKE_REAL_FINEFLOW": str(fineflow), "FAKE_CODE_VERSION": version, "FAKE_LOG": str(tmp / "fake.log")}
    env.update({k: str(v) for k, v in extra.items()})
    return env


def fake_study(fineflow: Path, tmp: Path, only: str, seeds: int, version: str = "fake-v1", extra_args=(),
               report: bool = False, **env):
    """A study through the fake solver, pinned to `version`; returns the completed process.
    The report (several seconds of plotting) only when asked for."""
    args = ["study", "paper", "--scale", "smoke", "--seeds", seeds, "--only", only, "--fineflow", FAKE,
            "--db", tmp / "study.db", "--runs", tmp / "runs", "--report", tmp / "report", "--code-version", version,
            "--progress-seconds", "0.5", "--threads", "1", "--workers", "2", *extra_args] + ([] if report else ["--no-report"])
    return pipeline(args, cwd=REPO, env=fake_env(fineflow, tmp, version, **env))


def runs_logged(tmp: Path) -> list[str]:
    log = tmp / "fake.log"
    return log.read_text().split("\n")[:-1] if log.exists() else []


def state(tmp: Path, study: str = "paper-smoke") -> dict:
    return json.loads((tmp / "runs" / "studies" / f"{study}.json").read_text())
