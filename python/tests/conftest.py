"""Shared fixtures: the quadnav command-line binary, to compare the bindings with."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `quadnav` binary: $QUADNAV_BIN, else the repository's target/release/quadnav.

    CI sets QUADNAV_BIN after `cargo test --release` built it; a missing binary there fails.
    """
    env = os.environ.get("QUADNAV_BIN")
    path = Path(env) if env else REPO / "target" / "release" / "quadnav"
    if not path.is_file():
        if env:
            pytest.fail(f"QUADNAV_BIN={env} does not exist")
        pytest.skip(f"{path} not built (cargo build --release at the repository root)")
    return path


def run_cli(cli: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Runs the binary with `args`, capturing its output as text."""
    return subprocess.run(
        [str(cli), *args], capture_output=True, text=True, check=check, timeout=600
    )
