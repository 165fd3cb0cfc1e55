"""The Python example of docs/analysis.md runs as written (on a small run directory in
place of runs/demo)."""
import os
import re

import numpy as np
from analysis_dumpwriter import write_dump

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
COLS = ("id", "type", "radius", "x", "y", "z", "vx", "vy", "vz", "d_ufx", "d_ufy", "d_ufz",
        "mass")


def test_python_example_of_the_analysis_docs_runs(tmp_path, capsys):
    with open(os.path.join(REPO, "docs", "analysis.md")) as fh:
        text = fh.read()
    block = re.search(r"## Python use\n\n```python\n(.*?)```", text, re.S).group(1)
    rng = np.random.default_rng(2)
    run = tmp_path / "runs" / "demo" / "dumps"
    run.mkdir(parents=True)
    sites = (np.stack(np.meshgrid(*3 * [np.arange(16)], indexing="ij"), -1).reshape(-1, 3)
             + 0.5) / 16
    for k in range(7):
        x = np.empty((8000, 3))
        x[::2] = sites[:4000] + rng.uniform(-0.01, 0.01, (4000, 3))
        x[1::2] = x[::2] + [0.0081, 0.0, 0.0]              # 4000 touching pairs
        write_dump(run / f"dump.{k:010d}.lammpstrj",
                   [{"positions": np.mod(x, 1.0), "time": float(k), "step": 100 * k,
                     "u_f": rng.normal(size=(8000, 3)), "mass": 2.65 * np.pi / 6 * 0.008**3}],
                   columns=COLS)
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(block, "docs/analysis.md", "exec"), {})
    finally:
        os.chdir(cwd)
    out = capsys.readouterr().out
    assert "[4000 4000 4000 4000 4000 4000 4000]" in out
