"""Shared fixtures: the repository root and the CLI binary the Python results are held to."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _binary() -> str:
    """The `wishbone` CLI: $WISHBONE_BIN, else the optimised build in the build directory."""
    env = os.environ.get("WISHBONE_BIN")
    if env:
        return env
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    exe = target / "release" / "wishbone"
    if exe.exists():
        return str(exe)
    found = shutil.which("wishbone")
    if found:
        return found
    pytest.fail("the wishbone CLI is not built: run `cargo build --release` or set WISHBONE_BIN")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """Run the CLI from the repository root: (exit code, stdout, stderr)."""
    exe = _binary()

    def run(*args, cwd=ROOT):
        p = subprocess.run([exe, *map(str, args)], cwd=cwd, capture_output=True, text=True)
        return p.returncode, p.stdout, p.stderr

    return run
