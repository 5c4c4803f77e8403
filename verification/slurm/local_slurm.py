"""A throw-away Slurm on this host for the tests (ctest label `slurm`): munged, slurmctld and
slurmd from Debian's munge and slurm-wlm (scripts/install-deps), one node with this machine's
CPUs, its slurm.conf, munge key, state and logs in a temporary folder, on free ports, so it
neither needs nor touches a system Slurm. Clients reach it through SLURM_CONF (`env()`)."""
from __future__ import annotations

import getpass
import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

DAEMONS = ("munged", "slurmctld", "slurmd")
CLIENTS = ("sbatch", "squeue", "scontrol", "scancel", "sinfo")


def missing_programs() -> list[str]:
    return [p for p in DAEMONS + CLIENTS if shutil.which(p) is None and not Path("/usr/sbin", p).exists()]


def _program(name: str) -> str:
    return shutil.which(name) or str(Path("/usr/sbin", name))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LocalSlurm:
    def __init__(self, root: Path):
        self.root = Path(root)
        self.conf = self.root / "slurm.conf"
        self.munge_dir = self.root / "munge"
        self.socket = self.munge_dir / "munge.socket"
        self.node = socket.gethostname()
        self.cpus = os.cpu_count() or 1
        self.started: list[tuple[str, Path]] = []  # (daemon, pid file), in start order

    def env(self) -> dict[str, str]:
        return {"SLURM_CONF": str(self.conf)}

    def command(self, *argv: str, check: bool = True, timeout: float = 60) -> subprocess.CompletedProcess:
        done = subprocess.run([_program(argv[0]), *argv[1:]], capture_output=True, text=True, timeout=timeout,
                              env=dict(os.environ, **self.env()))
        if check and done.returncode != 0:
            raise RuntimeError(f"{' '.join(argv)} exited {done.returncode}: {done.stderr.strip()}")
        return done

    def start(self) -> None:
        for sub in ("state", "spool", "log"):
            (self.root / sub).mkdir(parents=True, exist_ok=True)
        self.munge_dir.mkdir(mode=0o755, exist_ok=True)
        key = self.munge_dir / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        self._daemon("munged", self.munge_dir / "munged.pid",
                     ["--force", f"--key-file={key}", f"--socket={self.socket}", f"--pid-file={self.munge_dir / 'munged.pid'}",
                      f"--log-file={self.munge_dir / 'munged.log'}", f"--seed-file={self.munge_dir / 'munged.seed'}"])
        self._wait(lambda: self.socket.exists(), "munged's socket", self.munge_dir / "munged.log")
        self.conf.write_text(self._slurm_conf())
        self._daemon("slurmctld", self.root / "slurmctld.pid", ["-f", str(self.conf)])
        self._daemon("slurmd", self.root / "slurmd.pid", ["-f", str(self.conf)])
        self._wait(self._node_idle, f"node {self.node} idle in sinfo", self.root / "log" / "slurmd.log", timeout=60)

    def _slurm_conf(self) -> str:
        r = self.root
        return "\n".join([
            f"ClusterName=fineflowtest{os.getpid()}",
            f"SlurmctldHost={self.node}(127.0.0.1)",
            f"SlurmctldPort={_free_port()}",
            f"SlurmdPort={_free_port()}",
            "SlurmUser=root", "SlurmdUser=root",
            "AuthType=auth/munge", f"AuthInfo=socket={self.socket}", "CredType=cred/munge",
            f"StateSaveLocation={r / 'state'}", f"SlurmdSpoolDir={r / 'spool'}",
            f"SlurmctldPidFile={r / 'slurmctld.pid'}", f"SlurmdPidFile={r / 'slurmd.pid'}",
            f"SlurmctldLogFile={r / 'log' / 'slurmctld.log'}", f"SlurmdLogFile={r / 'log' / 'slurmd.log'}",
            # no cgroups in a container: plain process tracking, no task binding
            "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none",
            "SelectType=select/cons_tres", "SelectTypeParameters=CR_Core",
            "JobAcctGatherType=jobacct_gather/none", "AccountingStorageType=accounting_storage/none",
            "MpiDefault=none", "ReturnToService=2",
            # without accounting, ended jobs are known only while the controller keeps them
            "MinJobAge=3600",
            "SchedulerType=sched/backfill", "SchedulerParameters=sched_interval=1",
            "KillWait=5",
            "SlurmctldDebug=info", "SlurmdDebug=info",
            f"NodeName={self.node} NodeAddr=127.0.0.1 CPUs={self.cpus} State=UNKNOWN",
            f"PartitionName=test Nodes={self.node} Default=YES MaxTime=INFINITE State=UP",
        ]) + "\n"

    def _daemon(self, name: str, pid_file: Path, args: list[str]) -> None:
        done = subprocess.run([_program(name), *args], capture_output=True, text=True, timeout=60,
                              env=dict(os.environ, **self.env()))
        if done.returncode != 0:
            raise RuntimeError(f"{name} did not start (exit {done.returncode}): {done.stderr.strip()}")
        self.started.append((name, pid_file))

    def _node_idle(self) -> bool:
        done = self.command("sinfo", "--noheader", "--format=%T", check=False)
        return done.returncode == 0 and done.stdout.strip() == "idle"

    @staticmethod
    def _wait(ready, what: str, log: Path, timeout: float = 30) -> None:
        deadline = time.monotonic() + timeout
        while not ready():
            if time.monotonic() > deadline:
                tail = log.read_text(errors="replace")[-2000:] if log.exists() else "(no log)"
                raise RuntimeError(f"no {what} within {timeout} s; {log}:\n{tail}")
            time.sleep(0.2)

    def stop(self) -> None:
        """Cancels what is left in the queue, then stops the daemons (newest first)."""
        if self.started and self.started[-1][0] == "slurmd":
            self.command("scancel", "--full", f"--user={getpass.getuser()}", check=False)
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline:
                q = self.command("squeue", "--noheader", "--format=%i", check=False)
                if q.returncode != 0 or not q.stdout.strip():
                    break
                time.sleep(0.5)
        for name, pid_file in reversed(self.started):
            try:
                pid = int(pid_file.read_text().strip())
            except (OSError, ValueError):
                continue
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                continue
            deadline = time.monotonic() + 20
            while time.monotonic() < deadline:
                try:
                    os.kill(pid, 0)
                except ProcessLookupError:
                    break
                time.sleep(0.1)
            else:
                os.kill(pid, signal.SIGKILL)
        self.started.clear()
