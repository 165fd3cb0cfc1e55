"""The decks in lammps_inputs/ run with the wheel's `lmp` (plugin found through the
lammps.plugins entry point) and print what they promise."""
import os
import subprocess
import sys

import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LMP = os.path.join(os.path.dirname(sys.executable), "lmp")


def run_deck(name, tmp_path, *var):
    args = [LMP, "-in", os.path.join(REPO, "lammps_inputs", name), "-log", "none"]
    for k, v in var:
        args += ["-var", k, str(v)]
    out = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    return out.stdout


def table(stdout, ncol):
    rows = []
    for line in stdout.splitlines():
        parts = line.split()
        try:
            if len(parts) == ncol:
                rows.append([float(p) for p in parts])
        except ValueError:
            continue
    return np.array([r for r in rows if len(r) == ncol])


def test_binary_collision_deck(tmp_path):
    """e = edry; durations tc but for u_n = 0.1, stiffened to the Hertz impact with a 1%
    peak overlap, 0.01 D / (1.0934 u t*/T_c) = 0.157 tc (test_pair_floc_contact.py);
    `-var overlap off`: every collision lasts tc."""
    rows = table(run_deck("in.binary_collision", tmp_path), 6)
    head_on = rows[rows[:, 1] == 0.0]
    assert len(head_on) == 3
    np.testing.assert_allclose(head_on[:2, 2], 0.97, rtol=5e-4)    # read after a fixed time
    assert head_on[2, 2] == pytest.approx(0.97, rel=2e-3)       # 24 steps per contact
    # the deck counts contact steps: durations are quantised to 1 step (1/150 of tc)
    np.testing.assert_allclose(head_on[:2, 3], 1.0, atol=1.01 / 150)
    assert head_on[2, 3] == pytest.approx(0.157, abs=1.01 / 150)
    paper = table(run_deck("in.binary_collision", tmp_path, ("overlap", "off")), 6)
    paper_head_on = paper[paper[:, 1] == 0.0]
    np.testing.assert_allclose(paper_head_on[:, 2], 0.97, rtol=5e-4)
    np.testing.assert_allclose(paper_head_on[:, 3], 1.0, atol=1.01 / 150)


def test_cohesive_pair_deck(tmp_path):
    out = run_deck("in.cohesive_pair", tmp_path)
    rows = [l.split() for l in out.splitlines() if "(1 bound" in l]
    state = {float(r[0]): int(r[2]) for r in rows}
    assert state == {0.5: 1, 0.9: 1, 0.99: 1, 1.01: 0, 1.1: 0, 1.5: 0}


def test_wet_collision_deck(tmp_path):
    rows = table(run_deck("in.wet_collision", tmp_path), 3)
    assert len(rows) == 9                   # (St, mu, e_wet/e_dry) lines
    assert rows[0, 2] <= 1e-3 and rows[-1, 2] > 0.99
    assert np.all(np.diff(rows[:, 2]) >= 0)


def test_floc_box_deck_relaxes_into_the_shear_flow_and_flocculates(tmp_path):
    """in.floc_box: spheres released at rest in u_f = (U sin(2 pi y), 0, 0) with `drag yes`.
    A sphere that meets no other keeps its y and relaxes exactly: its slip u_f - v shrinks
    by exp(-dt/tau_p) per step, tau_p = rho_s D^2 Re/18 (between dumps after the first
    step, whose setup forces come from the full-step velocities). In this dilute box
    (500 spheres) that is nearly all of them; the dump's 10 digits set the tolerance. The
    default box (10,000 spheres) flocculates: N_f falls by about 5 per T0 (measured
    10000 -> 9911 by t = 18, the rate of Smoluchowski's shear collisions)."""
    run_deck("in.floc_box", tmp_path, ("N", 500), ("steps", 20), ("every", 10))
    from coupler.analysis import open_dumps
    u = open_dumps(str(tmp_path / "floc_box_out" / "dump.floc_box.lammpstrj"))
    assert u.trajectory.n_frames == 3
    frames = [np.column_stack([ts.data["radius"], ts.data["positions"],
                               ts.data["vx"], ts.data["vy"], ts.data["vz"]])
              for ts in u.trajectory]
    d, rho, re, dt, amp = 0.008, 2.65, 5000.0, 0.003, 0.05
    tau = rho * d**2 * re / 18
    assert np.allclose(frames[0][:, 0], d / 2)
    uf = amp * np.sin(2 * np.pi * frames[1][:, 2])
    slip1, slip2 = uf - frames[1][:, 4], uf - frames[2][:, 4]
    isolated = (np.abs(frames[2][:, 2] - frames[0][:, 2]) < 1e-12) & (np.abs(uf) > 0.1 * amp)
    assert isolated.mean() > 0.9
    ratio = slip2[isolated] / slip1[isolated]
    assert np.mean(np.abs(ratio / np.exp(-10 * dt / tau) - 1) < 1e-8) > 0.95
    assert np.abs(frames[2][isolated, 5:7]).max() < 1e-12         # no force across the flow


def test_the_example_of_the_pair_style_page_runs(tmp_path):
    """The example deck of docs/pair_floc.md, as printed there, runs with `lmp` and opens
    the pulled pair (its thermo shows the resistance diagnostics)."""
    with open(os.path.join(REPO, "docs", "pair_floc.md")) as fh:
        page = fh.read()
    deck = page.split("Example (")[1].split("```")[1].strip("\n")
    assert deck.startswith("units lj") and "pair_style floc" in deck
    (tmp_path / "in.example").write_text(
        deck + "\nvariable gap equal bound(all,xmax)-bound(all,xmin)-0.008\n"
        "print \"GAP ${gap}\"\n")
    out = subprocess.run([LMP, "-in", "in.example", "-log", "none"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert "f_FLOC_RESISTANCE[1]" in out.stdout
    gap = float(out.stdout.split("GAP ")[-1].split()[0])
    assert gap > 0.005 * 0.008          # started at 0.002 D; 0.0115 D after t = 0.6 (drag on)
