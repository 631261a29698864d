"""Shared by the Python tests: the module under test (build/python on PYTHONPATH), the
command-line tool beside it, the repository's root."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root():
    return ROOT


def cli_path():
    """The command-line tool: the one ctest passes in USVS_CLI, else build/bin/usvs."""
    return os.environ.get("USVS_CLI", str(ROOT / "build" / "bin" / "usvs"))


@pytest.fixture(scope="session")
def cli():
    """Runs `usvs ARGS` from the root."""
    exe = cli_path()

    def run(*args):
        return subprocess.run([exe, *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=600)

    return run


def cli_error(proc):
    """The message the command line printed for bad input: its one stderr line after 'usvs: error: '."""
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("usvs: error: "), proc.stderr
    return lines[0][len("usvs: error: "):]
