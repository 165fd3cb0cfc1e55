"""The README's main command path: `coupler demo` runs the embedded scene end to end."""
import csv
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_demo_pipeline(tmp_path, child_env):
    out = tmp_path / "demo"
    proc = subprocess.run([sys.executable, "-m", "coupler", "demo", "--out", str(out),
                           "--duration", "3"], env=child_env, cwd=tmp_path, timeout=900,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "stability numbers at insertion" in proc.stdout
    for name in ("frames.csv", "transitions.csv", "analysis.h5", "N_f.png"):
        assert (out / "analysis" / name).exists(), name
    with open(out / "analysis" / "frames.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4                                   # t = 0, 1, 2, 3
    assert int(float(rows[0]["N_f"])) == 10000              # inserted as single particles
    assert int(float(rows[-1]["N_f"])) < 10000              # and they started to flocculate
