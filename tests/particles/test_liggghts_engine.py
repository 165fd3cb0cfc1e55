"""pair floc on LIGGGHTS 3.8 (the optional second engine) against the LAMMPS build.

Both builds compile the same sources (custom_pairstyle/floc_engine.h holds the few API
spellings that differ) and both engines integrate with the same velocity Verlet of fix
nve/sphere, so a scene must give the same numbers on both, to round-off: the dry binary
collision (restitution, duration, overlap, spin), the pull-off of a cohesive pair, and the
lubricated opening of pulled chains through the implicit resistance solve (also across the
periodic boundary, where the solve exchanges ghost values). Skipped where LIGGGHTS and its
build of pair floc are absent (docs/liggghts.md says how to install them).
"""
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from coupler.particles import liggghts_instance
from floc_scenes import (D_P, DT_P, approach_under_cohesion, collide, open_chain, pull_off,
                         random_cluster, write_sphere_data)

HERE = os.path.dirname(os.path.abspath(__file__))
DECK = os.path.join(HERE, "..", "..", "lammps_inputs", "liggghts", "in.floc_cluster")
CLUSTER_STEPS = 1500     # as the LAMMPS rank test: every particle of the cluster collides

REASON = liggghts_instance.available()
pytestmark = pytest.mark.skipif(REASON is not None, reason=f"LIGGGHTS engine: {REASON}")

# Same code, same integrator: differences are round-off of the engines' own arithmetic
# around the pair style (the neighbor search, fix addforce, the position update).
ROUND_OFF = 1e-10


def same(a, b, rel=ROUND_OFF):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(np.abs(a).max(), np.abs(b).max(), 1e-300)
    return np.abs(a - b).max() <= rel * scale


@pytest.mark.parametrize("u_n, u_t, kw", [
    (1e-2, 0.0, {}),                       # head-on, resolved (e_dry, T_c)
    (0.1, 0.0, {}),                        # stiffened to bound the overlap
    (1e-2, 8e-3, {"friction": 0.15}),      # oblique: Coulomb sliding, spin
    (1e-2, 1e-3, {"friction": 0.5}),       # oblique: sticking tangential spring
], ids=["head-on", "fast", "sliding", "sticking"])
def test_dry_binary_collision_is_the_same_on_both_engines(u_n, u_t, kw):
    a = collide(u_n, u_t=u_t, engine="lammps", **kw)
    b = collide(u_n, u_t=u_t, engine="liggghts", **kw)
    assert a["duration"] is not None and b["duration"] == pytest.approx(a["duration"], rel=1e-9)
    for key in ("v", "omega", "x"):
        assert same(a[key], b[key]), key
    assert b["overlap_max"] == pytest.approx(a["overlap_max"], rel=1e-9)
    assert len(a["forces"]) == len(b["forces"]) and same(a["forces"], b["forces"])
    vrel = b["v"][0, 0] - b["v"][1, 0]
    if u_t == 0.0 and u_n == 1e-2:
        assert -vrel / u_n == pytest.approx(0.97, rel=5e-5)      # e_dry, on LIGGGHTS too


@pytest.mark.parametrize("ratio", [0.9, 1.1])
def test_pull_off_is_the_same_on_both_engines(ratio):
    """Bound below Co, free above it, with the same final gap on both engines."""
    gap_lammps, gap_liggghts = pull_off(ratio), pull_off(ratio, engine="liggghts")
    assert gap_liggghts == pytest.approx(gap_lammps, rel=1e-9)
    assert (gap_liggghts < 0.025) == (ratio < 1.0)


@pytest.mark.parametrize("start", [(0.3, 0.5, 0.5), (1.0 - 1.5 * D_P, 0.5, 0.5)],
                         ids=["inside", "across-the-boundary"])
def test_lubricated_opening_is_the_same_on_both_engines(start):
    """A 3-chain pulled apart at the Flo9 step through the implicit lubrication (fix
    floc/resistance): the same opening time on both engines."""
    t_lammps = open_chain(3, "stable", DT_P, start=start)
    t_liggghts = open_chain(3, "stable", DT_P, start=start, engine="liggghts")
    assert t_liggghts == pytest.approx(t_lammps, rel=1e-9)


def test_cohesive_approach_is_the_same_on_both_engines():
    t_lammps = approach_under_cohesion("stable", DT_P)
    assert approach_under_cohesion("stable", DT_P, engine="liggghts") == pytest.approx(
        t_lammps, rel=1e-9)


def test_input_error_names_the_problem():
    """LIGGGHTS 3.8 has no exceptions: an input error ends the process, with pair floc's own
    message on LIGGGHTS' screen output."""
    code = ("from coupler.particles.liggghts_instance import LiggghtsInstance\n"
            "l = LiggghtsInstance(['-log', 'none'], quiet=False)\n"
            "l.commands_list(['units lj', 'atom_style sphere', 'region b block 0 1 0 1 0 1',\n"
            "                 'create_box 1 b', 'pair_style floc mu 1e-3 tc 0.01 colour red'])\n"
            "print('not reached')\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, env=env, timeout=120)
    # read as bytes: about one error in five, LIGGGHTS 3.8's Error::all adds a "tip of the
    # day" line printed from a string it has already freed, so the output need not be UTF-8
    stdout, stderr = (o.decode(errors="replace") for o in (out.stdout, out.stderr))
    assert out.returncode != 0
    assert "not reached" not in stdout
    assert "Pair style floc: unknown keyword 'colour'" in stdout + stderr


def launcher():
    """The lmp_liggghts_floc launcher of this environment and LIGGGHTS' mpirun, or skip."""
    exe = shutil.which("lmp_liggghts_floc", path=os.path.dirname(sys.executable) + os.pathsep
                       + os.environ.get("PATH", ""))
    mpirun = shutil.which("mpirun.openmpi")
    if exe is None or mpirun is None:
        pytest.skip("the lmp_liggghts_floc launcher or OpenMPI's mpirun.openmpi is not installed")
    return exe, mpirun


def run_deck(tmp_path, ranks, name):
    """in.floc_cluster on the 200-sphere test cluster of the LAMMPS rank test, under
    LIGGGHTS' OpenMPI: id x y z vx vy vz wx wy wz by ID after CLUSTER_STEPS steps."""
    exe, mpirun = launcher()
    data = tmp_path / "cluster.data"
    if not data.exists():
        write_sphere_data(data, *random_cluster(200, seed=3))
    out = tmp_path / f"{name}.dump"
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    cmd = [mpirun, "-np", str(ranks), exe, "-in", DECK, "-var", "data", str(data), "-var",
           "steps", str(CLUSTER_STEPS), "-var", "out", str(out), "-screen", "none", "-log", "none"]
    subprocess.run(cmd, check=True, env=env, cwd=tmp_path, timeout=300)
    return np.loadtxt(out, skiprows=9)


@pytest.mark.mpi
def test_one_vs_two_ranks_and_against_lammps(tmp_path, child_env):
    """The 200-sphere cluster (contacts, cohesion, lubrication crossing the rank boundary)
    through the launcher on 1 and 2 LIGGGHTS ranks, and through the LAMMPS build: the same
    trajectory to round-off (measured: 1e-13 between the rank counts, 8e-14 D_p between the
    engines, after 1500 steps)."""
    one, two = run_deck(tmp_path, 1, "one"), run_deck(tmp_path, 2, "two")
    assert np.abs(one[:, 1:4] - two[:, 1:4]).max() / D_P < 1e-8
    assert np.abs(one[:, 4:7]).max() > 0.01          # the cluster really moved
    lammps = tmp_path / "lammps.npy"
    subprocess.run([sys.executable, os.path.join(HERE, "cluster_run.py"), str(lammps), "--steps",
                    str(CLUSTER_STEPS)], check=True, env=child_env, cwd=tmp_path, timeout=300)
    ref = np.load(lammps)
    assert np.abs(one[:, 1:4] - ref[:, :3]).max() / D_P < 1e-8
    assert np.abs(one[:, 4:10] - ref[:, 3:9]).max() < 1e-8 * np.abs(ref[:, 3:9]).max()


def test_stock_granular_peer_is_calibrated_as_documented():
    """LIGGGHTS' hertz + sjkr model of the peer rung (coupler.particles.stock_granular): the
    normal force LIGGGHTS computes between two spheres at rest at overlap delta is
    k_c pi (R delta - delta^2/4) - k_n delta^(3/2) (StockGranular.attraction), with k_n the
    rigid contacts' static floor (Hertz 4/3 E* sqrt(R*) from the Young's modulus given), and
    its largest attraction is the paper's Co (the pull-off force the cohesion energy density
    was chosen for)."""
    from coupler.particles.engines import new_engine
    from coupler.particles.floc_system import build_spheres
    from coupler.particles.stock_granular import StockGranular
    # Flo9's: the reference load of its rigid contacts at G = 0.65, pull-off Co
    model = StockGranular(d_p=D_P, f_ref=1.59e-7, overlap=0.01, co=1.2e-7, edry=0.97,
                          friction=0.15)
    assert model.pull_off() == pytest.approx(1.2e-7, rel=1e-12)
    deltas = np.linspace(1e-5, 4e-2, 400) * D_P
    force = []
    for delta in deltas:
        lmp = new_engine("liggghts")
        build_spheres(lmp, [[0.3, 0.5, 0.5], [0.3 + D_P - delta, 0.5, 0.5]], D_P, 2.65, model,
                      1e-3, skin=0.5 * D_P)
        lmp.command("run 0")
        force.append(lmp.numpy.extract_atom("f")[0, 0])      # on sphere 1, towards sphere 2
        lmp.close()
    expected = np.array([model.attraction(d) for d in deltas])
    assert np.allclose(force, expected, rtol=1e-9, atol=1e-20)
    # the largest attraction found on a scan with 1e-4 D_p spacing is Co to its sampling error
    assert max(force) == pytest.approx(1.2e-7, rel=1e-3)
