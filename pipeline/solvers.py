"""How the pipeline calls the solvers and the fineflow command (docs/formats.md, docs/architecture.md).

The pipeline never computes what the C++ side owns: case ids and canonical forms come from
`fineflow case`, metrics from `fineflow metrics`, database writes from `fineflow db ingest`."""
from __future__ import annotations

import ctypes
import json
import os
import re
import shutil
import signal
import subprocess
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
BUILT_FINEFLOW = REPO_ROOT / "build" / "release" / "fineflow"
YADE_RUN_CASE = REPO_ROOT / "yade_cases" / "run_case.py"
SOLVERS = ("core", "yade")


class CommandError(RuntimeError):
    """A fineflow/yade command failed; the message holds the command and its error output."""


def _die_with_parent() -> None:
    # A child must not outlive a killed pipeline: an orphaned solver would keep writing a run
    # folder that the next (resumed) study is about to replace.
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def spawn(argv: list[str], log_path: Path, env: dict | None = None) -> subprocess.Popen:
    """Start a long child in its own process group, its stdout and stderr into log_path."""
    log_path.parent.mkdir(parents=True, exist_ok=True)
    log = open(log_path, "ab")
    try:
        return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, preexec_fn=_die_with_parent, env=env)
    finally:
        log.close()


def _check(argv: list[str], timeout: float | None = None) -> str:
    try:
        done = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    except FileNotFoundError as e:
        raise CommandError(f"{argv[0]}: not found ({e})") from None
    except subprocess.TimeoutExpired:
        raise CommandError(f"{' '.join(map(str, argv))}: no answer within {timeout} s") from None
    if done.returncode != 0:
        detail = [l.strip() for l in (done.stderr or done.stdout).splitlines() if l.strip()]
        text = " / ".join(detail)
        raise CommandError(f"{' '.join(map(str, argv))} exited {done.returncode}: "
                           + ((text if len(text) <= 400 else "..." + text[-400:]) or "(no output)"))
    return done.stdout


def default_fineflow() -> Path:
    """The fineflow the study runs without --fineflow: the source tree's build
    (build/release/fineflow) when there is one, else the one installed beside this pipeline
    (PREFIX/bin for PREFIX/share/fineflow/pipeline), else `fineflow` on PATH."""
    candidates = [BUILT_FINEFLOW]
    if REPO_ROOT.parent.name == "share":
        candidates.append(REPO_ROOT.parent.parent / "bin" / "fineflow")
    for path in candidates:
        if path.is_file() and os.access(path, os.X_OK):
            return path
    found = shutil.which("fineflow")
    return Path(found) if found else BUILT_FINEFLOW


class Fineflow:
    def __init__(self, path: str | os.PathLike | None = None):
        self.path = str(path or default_fineflow())

    def case_info(self, case_file: Path) -> dict:
        """`fineflow case FILE`: at least {"case_id", "canonical"}; a binary that also says its
        "code_version" lets resume compare against the binary rather than the source tree."""
        out = _check([self.path, "case", str(case_file)], timeout=120)
        try:
            answer = json.loads(out)
            answer["case_id"], answer["canonical"]
            return answer
        except (ValueError, KeyError, TypeError) as e:
            raise CommandError(f"{self.path} case {case_file}: unexpected output ({e}): {out[:200]!r}") from None

    def run_argv(self, case_file: Path, out_dir: Path, threads: int) -> list[str]:
        return [self.path, "run", str(case_file), "--out", str(out_dir), "--threads", str(threads)]

    def resume_argv(self, run_dir: Path, threads: int) -> list[str]:
        """Continues the run in `run_dir` from its checkpoint.json (as pipeline/slurm_job.sh does)."""
        return [self.path, "run", "--resume", str(run_dir), "--threads", str(threads)]

    def metrics(self, run_dir: Path) -> None:
        _check([self.path, "metrics", str(run_dir)])

    def ingest(self, run_dir: Path, db: Path, study: str) -> None:
        _check([self.path, "db", "ingest", str(run_dir), "--db", str(db), "--study", study])


def yade_run_argv(case_file: Path, out_dir: Path, yade: str = "yade") -> list[str]:
    return [yade, "-n", "-x", str(YADE_RUN_CASE), str(case_file), str(out_dir)]


def yade_resume_argv(run_dir: Path, yade: str = "yade") -> list[str]:
    """Continues the YADE run in `run_dir` from its checkpoint (as pipeline/slurm_job.sh does)."""
    return [yade, "-n", "-x", str(YADE_RUN_CASE), "--resume", str(run_dir)]


def source_code_version(root: Path = REPO_ROOT) -> str:
    """The code version of the source tree, by the same command as cmake/version.cmake, so it
    equals the code_version a freshly built binary writes into run.json; "unknown" outside a
    source tree (an installed pipeline: the binary's own code version then counts)."""
    if not (root / ".git").exists():
        return "unknown"
    try:
        return _check(["git", "-C", str(root), "describe", "--always", "--tags", "--dirty", "--abbrev=12"]).strip()
    except CommandError:
        return "unknown"


_DESCRIBE = re.compile(r"^(?:(?P<tag>.+)-(?P<ahead>\d+)-g)?(?P<hash>[0-9a-f]{7,40})(?P<dirty>-dirty)?$")


def same_code_version(expected: str | None, recorded: str | None) -> bool:
    """Whether a run's recorded code_version is `expected`. `git describe` strings that differ
    only in how far the commit hash is abbreviated name the same code: the core bakes in
    `--abbrev=12`, yade_cases/run_case.py records git's default abbreviation (7+ digits)."""
    if expected is None or recorded is None:
        return expected == recorded
    if expected == recorded:
        return True
    a, b = _DESCRIBE.match(expected), _DESCRIBE.match(recorded)
    if not a or not b or (a["tag"], a["ahead"], a["dirty"]) != (b["tag"], b["ahead"], b["dirty"]):
        return False
    return a["hash"].startswith(b["hash"]) or b["hash"].startswith(a["hash"])
