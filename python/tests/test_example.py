"""The example script runs and prints its certificate and its fragility check."""

import pathlib
import subprocess
import sys

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "seed_sync.py"


def test_seed_sync_example(tmp_path):
    out = subprocess.run(
        [sys.executable, str(EXAMPLE), "--buildings", "40", "--out", str(tmp_path / "drifts.png")],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert "certified: True" in out.stdout
    assert "of 40 buildings" in out.stdout
    assert "largest:" in out.stdout
    assert "benchmark criteria: J1" in out.stdout
