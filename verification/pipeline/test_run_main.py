"""scripts/run-main skips the package install when every package is present and the build when
build/release/fineflow is the sources' build, saying so on one line; a stale build, a source
changed after the binary, a missing package or a missing binary is built or installed. Run in a
throw-away git tree holding the two scripts, a fake binary (its --version as the build recorded
it), fakes of dpkg-query, apt-get and cmake, and a fake `pipeline` that only says it ran: no
apt, no build and no study (a few seconds)."""
import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from conftest import REPO


def _sh(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("#!/bin/sh\n" + text)
    path.chmod(0o755)


def _git(tree: Path, *args) -> str:
    return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tree, check=True,
                          capture_output=True, text=True).stdout.strip()


@pytest.fixture
def tree(tmp_path):
    tree = tmp_path / "tree"
    for script in ("run-main", "install-deps"):
        (tree / "scripts").mkdir(parents=True, exist_ok=True)
        shutil.copy(REPO / "scripts" / script, tree / "scripts" / script)
    (tree / "core").mkdir()
    (tree / "core" / "engine.cpp").write_text("int f() { return 1; }\n")
    (tree / "CMakeLists.txt").write_text("project(t)\n")
    (tree / ".gitignore").write_text("build/\n")
    (tree / "pipeline").mkdir()
    (tree / "pipeline" / "__init__.py").write_text("")  # a regular package, as the real one is
    (tree / "pipeline" / "__main__.py").write_text(f"import sys\nopen({str(tmp_path / 'study')!r}, 'w').write(' '.join(sys.argv[1:]))\n")
    _git(tree, "init", "-q")
    _git(tree, "add", ".")
    _git(tree, "commit", "-q", "-m", "one")
    # the binary answers --version with what the build recorded (build/release/version)
    _sh(tree / "build" / "release" / "fineflow", 'cat "$(dirname "$0")/version"\n')
    (tree / "build" / "release" / "CMakeCache.txt").write_text("")
    bin_dir = tmp_path / "bin"
    for tool in ("apt-get", "cmake"):  # log that they ran
        _sh(bin_dir / tool, f'echo "$*" >> {tmp_path / tool}.log\n')
    # dpkg-query: every package installed, but those named in $MISSING_PACKAGES
    _sh(bin_dir / "dpkg-query", 'for p; do :; done\ncase " $MISSING_PACKAGES " in *" $p "*) exit 1 ;; esac\n'
        'printf "install ok installed"\n')
    return tree


def _built(tree: Path, version: str) -> None:
    (tree / "build" / "release" / "version").write_text(version + "\n")
    later = time.time() + 2  # the binary built after every source
    os.utime(tree / "build" / "release" / "fineflow", (later, later))


def _run(tree: Path, *args, missing: str = ""):
    # without PYTHONPATH: ctest's points at the repository, whose pipeline package would then win
    # over the tree's fake and run a real study
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(PATH=f"{tree.parent / 'bin'}:{os.environ['PATH']}", MISSING_PACKAGES=missing)
    return subprocess.run(["sh", str(tree / "scripts" / "run-main"), *args], cwd=tree.parent, env=env,
                          capture_output=True, text=True, timeout=60)


def _line(tree: Path, *args, missing: str = "") -> str:
    done = _run(tree, "--check", *args, missing=missing)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) == 1 and lines[0].startswith("run-main: "), done.stdout
    return lines[0]


def _describe(tree: Path) -> str:
    return _git(tree, "describe", "--always", "--tags", "--dirty", "--abbrev=12")


def test_a_current_build_and_installed_packages_are_skipped_saying_why(tree):
    version = _describe(tree)
    _built(tree, version)
    assert _line(tree) == ("run-main: skipped the package install (every package present); skipped the build "
                           f"(build/release/fineflow is {version}, the tree's version)")
    done = _run(tree, "--seeds", "3")
    assert done.returncode == 0, done.stderr
    logs = tree.parent
    assert not (logs / "cmake.log").exists() and not (logs / "apt-get.log").exists(), "neither built nor installed"
    assert (logs / "study").read_text() == "study main --scale quick --workers 2 --threads 1 --seeds 3"


def test_a_build_of_another_commit_is_rebuilt(tree):
    old = _describe(tree)
    _built(tree, old)
    (tree / "core" / "engine.cpp").write_text("int f() { return 2; }\n")
    _git(tree, "commit", "-q", "-am", "two")
    new = _describe(tree)
    assert _line(tree).endswith(f"; building (build/release/fineflow is {old}, the tree is {new})")
    assert _run(tree).returncode == 0
    configure, build = (tree.parent / "cmake.log").read_text().splitlines()
    # -j $(nproc): nproc heeds OMP_NUM_THREADS, which ctest sets to 1
    assert configure == "--preset release" and build.startswith("--build --preset release -j ")


def test_a_tree_with_changes_is_current_until_a_source_is_newer_than_the_binary(tree):
    (tree / "core" / "engine.cpp").write_text("int f() { return 3; }\n")
    version = _describe(tree)
    assert version.endswith("-dirty")
    _built(tree, version)
    assert _line(tree).endswith(f"; skipped the build (build/release/fineflow is {version} and no source changed "
                                "after it was built)")
    (tree / "docs.md").write_text("not a source\n")  # new, but not something the binary is built from
    later = time.time() + 5
    os.utime(tree / "docs.md", (later, later))
    assert "skipped the build" in _line(tree)
    os.utime(tree / "core" / "engine.cpp", (later, later))
    assert _line(tree).endswith("; building (core/engine.cpp changed after build/release/fineflow was built)")
    (tree / "core" / "new.cpp").write_text("")  # an untracked source counts too
    os.utime(tree / "core" / "engine.cpp", (0, 0))
    os.utime(tree / "core" / "new.cpp", (later, later))
    assert _line(tree).endswith("; building (core/new.cpp changed after build/release/fineflow was built)")


def test_no_binary_a_missing_package_and_the_options_that_skip_both(tree):
    binary = tree / "build" / "release" / "fineflow"
    binary.rename(binary.with_name("aside"))
    assert _line(tree).endswith("; building (there is no configured build/release/fineflow)")
    binary.with_name("aside").rename(binary)
    assert _line(tree, missing="yade").startswith("run-main: installing the packages (missing yade); ")
    assert _line(tree, "--no-deps", "--no-build", missing="yade") == \
        "run-main: skipped the package install (--no-deps); skipped the build (--no-build)"
    _built(tree, "0123456789ab")  # another version, unlike the tree's
    done = _run(tree, "--no-build", missing="yade")
    assert done.returncode == 0, done.stderr
    assert not (tree.parent / "cmake.log").exists(), "--no-build builds nothing, whatever the binary's version"
    assert "yade" in (tree.parent / "apt-get.log").read_text().split("\n")[1], "the missing package installed"
