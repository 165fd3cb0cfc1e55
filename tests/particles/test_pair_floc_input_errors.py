"""pair_style floc refuses bad input with a LAMMPS error that names the problem."""
import pytest

from coupler.particles.lammps_instance import new_lammps

BOX = ["units lj", "region b block 0 1 0 1 0 1"]


def error_of(commands, atom_style="sphere"):
    lmp = new_lammps()
    lmp.commands_list(BOX[:1] + [f"atom_style {atom_style}"] + BOX[1:] + ["create_box 1 b"])
    if atom_style != "sphere":
        lmp.command("mass 1 1.0")
    lmp.command("create_atoms 1 single 0.5 0.5 0.5")
    with pytest.raises(Exception) as err:
        lmp.commands_list(commands)
    lmp.close()
    return str(err.value)


@pytest.mark.parametrize("style, message", [
    ("floc mu 0.1 tc 0.1 bogus 3", "unknown keyword 'bogus'"),
    ("floc tc 0.1", "'mu'"),
    ("floc mu 0.1", "'tc'"),
    ("floc mu -1 tc 0.1", "'mu'"),
    ("floc mu 0.1 tc -0.1", "'tc'"),
    ("floc mu 0.1 tc 0.1 edry 1.5", "edry"),
    ("floc mu 0.1 tc 0.1 friction -1", "friction"),
    ("floc mu 0.1 tc 0.1 hco -0.05", "hco"),
    ("floc mu 0.1 tc 0.1 zmin 0.06", "zmin"),
    ("floc mu 0.1 tc 0.1 hlub 0.7", "hlub"),
    ("floc mu 0.1 tc 0.1 lubrication implicit", "lubrication must be"),
    ("floc mu 0.1 tc", "needs a value"),
])
def test_bad_pair_style_arguments(style, message):
    assert message in error_of([f"pair_style {style}"])


def test_negative_cohesive_number():
    assert "Co must be >= 0" in error_of(["pair_style floc mu 0.1 tc 0.1", "pair_coeff 1 1 -1"])


def test_missing_pair_coeff():
    msg = error_of(["comm_modify vel yes", "pair_style floc mu 0.1 tc 0.1", "run 0"])
    assert "pair coeffs are not set" in msg          # LAMMPS' own check, before init_one


def test_wrong_atom_style():
    msg = error_of(["pair_style floc mu 0.1 tc 0.1", "pair_coeff 1 1 0", "run 0"], atom_style="atomic")
    assert "requires atom_style sphere" in msg


def test_ghost_velocities_required():
    msg = error_of(["pair_style floc mu 0.1 tc 0.1", "pair_coeff 1 1 0", "run 0"])
    assert "comm_modify vel yes" in msg


def test_plugin_dir_override_must_hold_the_plugin(tmp_path, child_env):
    """FLOC_PLUGIN_DIR (a development build, docs/testing.md) pointing at a folder without
    flocplugin.so is an error that names the variable, not a LAMMPS without pair floc."""
    import subprocess
    import sys
    env = dict(child_env, FLOC_PLUGIN_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", "import lammps"], env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode != 0
    assert f"FLOC_PLUGIN_DIR={tmp_path} holds no flocplugin.so" in out.stderr


@pytest.mark.parametrize("modify, message", [
    ("reneighbor -1", "N must be >= 0"),
    ("reneighbor", "expected a step interval"),
    ("setup maybe", "setup maybe: expected keep or solve"),
    ("setup", "expected keep or solve"),
    ("bogus 1", "Unknown pair_modify keyword: bogus"),   # others go to LAMMPS
])
def test_bad_pair_modify_keywords(modify, message):
    assert message in error_of(["pair_style floc mu 0.1 tc 0.1", f"pair_modify {modify}"])
