"""Pinned reference values of pair_style floc, in the manner of LAMMPS' own force-style tests
(unittest/force-styles: a fixed configuration, forces, energy and virial at setup and after a
few steps, compared with stored numbers).

Eight spheres of two sizes in a periodic box, one pair across the boundary, with every force
of the style at work: a Hertz contact (overlapping at the start), a contact between unequal
spheres, cohesive pairs in range, lubricated pairs inside h_lub (normal and tangential, the
implicit solve converged to 1e-12), Stokes drag, and tangential springs that build up over
the steps. Pinned: the force and torque on every atom, the total energy of the pairs
(compute pe), the pair virial (compute pressure ... virial) and compute pair/local (the
style's single()), at `run 0` and after 60 steps; also the positions after 60 steps.

A change in any force law, calibration or integration shows up here as a value change; if
the change is intended, regenerate the file and say why in the commit:

    python tests/particles/test_pair_floc_reference.py --write

Tolerance 1e-9 of each quantity's largest magnitude: the values are deterministic, and
newton off only reorders sums (round-off, ~1e-15 relative).
"""
import json
import os
import sys

import numpy as np
import pytest

from coupler.particles.floc_system import FlocPairStyle, build_spheres, gather_by_id
from coupler.particles.lammps_instance import new_lammps

HERE = os.path.dirname(os.path.abspath(__file__))
REFERENCE = os.path.join(HERE, "pair_floc_reference.json")
D = 0.008
BOX = 0.1
STEPS = 60
DT = 0.003
RTOL = 1e-9


def scene():
    """Positions, diameters, velocities and angular velocities of the reference scene."""
    big = 1.2 * D
    x = np.array([
        [0.050, 0.050, 0.050],
        [0.050 + 0.995 * D, 0.050, 0.050],                                    # contact
        [0.050 + 0.995 * D + 0.6 * D * 1.02, 0.050 + 0.8 * D * 1.02, 0.050],   # cohesive
        [0.050, 0.050 + 0.5 * (D + big) * 0.995, 0.0505],        # unequal contact with 0
        [0.020, 0.030, 0.070],
        [0.020 + 1.06 * D * 0.6, 0.030, 0.070 + 1.06 * D * 0.8],  # lubricated, gap 0.06 D
        [0.0015, 0.080, 0.030],
        [(0.0015 - 1.004 * D) % BOX, 0.080, 0.030],        # across x = 0, cohesive gap
    ])
    d = np.full(8, D)
    d[3] = big
    rng = np.random.default_rng(7)
    v = 2e-3 * rng.standard_normal((8, 3))
    omega = 0.2 * rng.standard_normal((8, 3))
    return x, d, v, omega


def evaluate(newton="on"):
    """The pinned quantities at run 0 and after STEPS steps (dict of nested lists)."""
    x, d, v, omega = scene()
    pair = FlocPairStyle(mu=2e-4, tc=150 * DT, co=1.2e-7, drag=True, tolerance=1e-12)
    lmp = new_lammps()
    lmp.command(f"newton {newton}")
    build_spheres(lmp, x, d, 2.65, pair, DT, v=v, omega=omega, box=(BOX,) * 3,
                  skin=0.3 * D)
    lmp.commands_list(["compute pe all pe", "compute pv all pressure NULL virial",
                       "compute pl all pair/local dist eng force",
                       "thermo_style custom step c_pe c_pv"])
    out = {}
    for label, steps in (("init", 0), ("run", STEPS)):
        lmp.command(f"run {steps}")
        rows = np.array(lmp.numpy.extract_compute("pl", 2, 2)).reshape(-1, 3)
        rows = rows[np.argsort(rows[:, 0])]
        out[label] = {
            "f": gather_by_id(lmp, "f").tolist(),
            "torque": gather_by_id(lmp, "torque").tolist(),
            "pe": float(lmp.extract_compute("pe", 0, 0)),
            "virial": list(lmp.numpy.extract_compute("pv", 0, 1)),
            "pair_local": rows.tolist(),
        }
        if steps:
            out[label]["x"] = gather_by_id(lmp, "x").tolist()
    lmp.close()
    return out


def compare(actual, expected, where=""):
    if isinstance(expected, dict):
        assert set(actual) == set(expected), where
        for k in expected:
            compare(actual[k], expected[k], f"{where}/{k}")
        return
    a, e = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert a.shape == e.shape, f"{where}: shape {a.shape} != {e.shape}"
    scale = np.abs(e).max() if e.size else 0.0
    np.testing.assert_allclose(a, e, rtol=0, atol=RTOL * scale + 1e-300, err_msg=where)


@pytest.fixture(scope="module")
def reference():
    with open(REFERENCE) as fh:
        return json.load(fh)


def test_the_scene_exercises_every_force(reference):
    """Guard on the scene itself: contacts, cohesion and lubrication all act at setup."""
    rows = np.asarray(reference["init"]["pair_local"])
    gaps = rows[:, 0]
    assert len(rows) >= 5
    assert (rows[:, 2] > 0).any() and (rows[:, 2] < 0).any()     # repulsive and cohesive
    assert np.abs(np.asarray(reference["init"]["torque"])).max() > 0
    assert gaps.min() < D < gaps.max()


@pytest.mark.parametrize("newton", ["on", "off"])
def test_pinned_forces_energy_virial_and_single(reference, newton):
    compare(evaluate(newton), reference)


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/particles/test_pair_floc_reference.py --write")
    with open(REFERENCE, "w") as fh:
        json.dump(evaluate(), fh, indent=1)
    print(f"wrote {REFERENCE}")
