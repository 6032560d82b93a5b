"""Where the tests find the repository, its scenarios and the command line they compare
the package against (``coordinator`` and the node binaries of the same build:
``$AGRITRAIN_BIN_DIR``, set by scripts/test, else target/debug)."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def bin_dir() -> Path:
    return Path(os.environ.get("AGRITRAIN_BIN_DIR", ROOT / "target" / "debug"))


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """Runs ``coordinator`` with arguments; returns the finished process (text output)."""
    exe = bin_dir() / "coordinator"
    if not exe.exists():
        pytest.fail(f"{exe} not found: build the workspace first (cargo build --bins)")

    def call(*args, check=True):
        p = subprocess.run(
            [str(exe), *map(str, args)], capture_output=True, text=True, timeout=600
        )
        if check and p.returncode != 0:
            raise AssertionError(f"coordinator {' '.join(map(str, args))}: {p.stderr}")
        return p

    return call
