"""The Slurm tests (ctest label `slurm`): a real Slurm started on this host for the session."""
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))

from local_slurm import LocalSlurm, missing_programs  # noqa: E402


@pytest.fixture(scope="session")
def slurm():
    if os.geteuid() != 0:
        pytest.skip("the Slurm tests start munged, slurmctld and slurmd as root (SlurmUser=root): "
                    "run them as root, e.g. in the CI container")
    missing = missing_programs()
    if missing:
        pytest.fail(f"{', '.join(missing)} not found: scripts/install-deps installs slurm-wlm and munge")
    root = Path(tempfile.mkdtemp(prefix="fineflow-slurm-"))
    cluster = LocalSlurm(root)
    try:
        cluster.start()
    except Exception:
        cluster.stop()
        raise
    yield cluster
    cluster.stop()
    shutil.rmtree(root, ignore_errors=True)
