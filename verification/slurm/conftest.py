"""The Slurm tests (ctest label `slurm`): a real Slurm started on this host for the session."""
import os
import shutil
import signal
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

    def interrupted(*_):
        raise KeyboardInterrupt  # a SIGTERM (a kill, a timeout) still stops the daemons below
    previous = signal.signal(signal.SIGTERM, interrupted)
    try:
        cluster.start()
        yield cluster
    finally:
        cluster.stop()
        signal.signal(signal.SIGTERM, previous)
        shutil.rmtree(root, ignore_errors=True)
