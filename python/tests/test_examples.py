"""The examples run headless."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_office_eta_min_runs_and_reports_the_thesis_outcome(tmp_path):
    # GIVEN the office example, WHEN run headless (with matplotlib if installed)
    r = subprocess.run(
        [sys.executable, str(EXAMPLES / "office_eta_min.py"), "--out", str(tmp_path / "eta.png")],
        capture_output=True, text=True, timeout=300, check=True,
    )
    # THEN it prints both flights: se3 touches, vrf keeps clear (thesis §6.2.1)
    lines = {l.split(":")[0].strip(): l for l in r.stdout.splitlines() if ":" in l}
    assert "completed_with_contacts" in lines["se3"]
    assert "contacts 0" in lines["vrf"]
    # AND it drew the figure, or said how to get matplotlib
    assert (tmp_path / "eta.png").is_file() or "matplotlib is not installed" in r.stdout
