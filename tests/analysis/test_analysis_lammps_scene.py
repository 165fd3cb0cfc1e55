"""A trajectory written by LAMMPS itself (stock pair_style granular with JKR cohesion in a
steady ABC flow): our flocs must be LAMMPS' own clusters, and the analysis invariants hold.

For identical spheres the bond test ``gap < h_co/2`` is a centre distance below
``D_p (1 + hco/2)``, which is exactly what ``compute cluster/atom`` uses as its cut-off, so
the two partitions must agree frame by frame (an independent implementation, other
neighbour lists, LAMMPS' minimum image).
"""
import numpy as np
import pytest

from coupler.analysis import FlocAnalysis, open_dumps

D = 0.008


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    from mpi4py import MPI  # noqa: F401  (before lammps, project convention)
    import lammps
    path = tmp_path_factory.mktemp("scene") / "dump.lammpstrj"
    box, u0, k, tau_p = 0.1, 0.5, 2 * np.pi / 0.1, 0.01
    cut = D * (1 + 0.05 / 2)
    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none"])
    lmp.commands_string(f"""
        units lj
        atom_style sphere
        comm_modify vel yes
        region b block 0 {box} 0 {box} 0 {box} units box
        create_box 1 b
        create_atoms 1 random 150 4321 NULL overlap 0.0085 maxtry 1000 units box
        set type 1 diameter {D}
        set type 1 density 2.65
        pair_style granular
        pair_coeff * * jkr 1000.0 300.0 0.3 0.002 damping mass_velocity tangential linear_history 300.0 1.0 0.15 cutoff 0.009
        neighbor 0.002 bin
        variable ufx atom {u0}*(sin({k}*z)+cos({k}*y))
        variable ufy atom {u0}*(sin({k}*x)+cos({k}*z))
        variable ufz atom {u0}*(sin({k}*y)+cos({k}*x))
        fix drag all addforce v_fx v_fy v_fz
        variable fx atom -mass/{tau_p}*(vx-v_ufx)
        variable fy atom -mass/{tau_p}*(vy-v_ufy)
        variable fz atom -mass/{tau_p}*(vz-v_ufz)
        fix move all nve/sphere
        compute clu all cluster/atom {cut}
        timestep 1e-4
        dump d all custom 250 {path} id type radius x y z vx vy vz v_ufx v_ufy v_ufz c_clu
        dump_modify d time yes format float %.15g colname v_ufx d_ufx colname v_ufy d_ufy colname v_ufz d_ufz
        run 5000
    """)
    lmp.close()
    return path


def test_flocs_are_lammps_clusters(scene):
    u = open_dumps(str(scene))
    assert u.trajectory.n_frames == 21
    analysis = FlocAnalysis(u, eta=2.5 * D, dT=0.1).run()
    labels = analysis.results.statistics.labels
    merged = 0
    for f, ts in enumerate(u.trajectory):
        ours, theirs = labels[f], ts.data["c_clu"].astype(np.int64)
        pairs = np.unique(np.stack([ours, theirs]), axis=1)
        assert pairs.shape[1] == np.unique(ours).size == np.unique(theirs).size
        merged += ts.data["radius"].size - np.unique(ours).size
    assert merged > 50                     # the scene does flocculate


def test_invariants_on_the_lammps_scene(scene):
    u = open_dumps(str(scene))
    res = FlocAnalysis(u, eta=2.5 * D, dT=0.1).run().results
    fr, fl, tr = res.statistics.frames, res.statistics.flocs, res.transitions.table
    assert np.all(fr["N"] == 150)
    np.testing.assert_array_equal(np.bincount(fl["frame"], weights=fl["N_p"]), 150)
    np.testing.assert_allclose(fr["N_p_mean"], 150 / fr["N_f"])
    assert np.all(fl["D_f"] >= D * (1 - 1e-12)) and np.all(fl["D_f"] >= fl["D_g"] - 1e-15)
    # Bonds are at most D (1 + hco/2) long, so D_f <= 1.025 N_p D: a lower bound on n_f
    # (a straight chain with gaps has n_f slightly below 1).
    lar = fl["N_p"] >= 3
    assert np.all(fl["D_f"] <= 1.025 * fl["N_p"] * D * (1 + 1e-12))
    assert np.all(fl["n_f"][lar] >= np.log(fl["N_p"][lar]) / np.log(1.025 * fl["N_p"][lar]) - 1e-12)
    assert fr["N_f"][-1] < fr["N_f"][0]
    assert tr["t_start"].size == u.trajectory.n_frames - 4          # dT = 4 dump intervals
    np.testing.assert_allclose(tr["theta_id"] + tr["theta_ad"] + tr["theta_br"], 1.0)
    np.testing.assert_allclose(tr["theta_big_br"] + tr["theta_big_id_gro"] + tr["theta_big_id_shr"]
                               + tr["theta_big_ad"], tr["theta_big"], atol=1e-12)
    # single particles never shrink: every id,shr floc has two or more particles
    np.testing.assert_array_equal(tr["theta_id_shr_np2"], tr["theta_id_shr"])
    assert np.all(tr["theta_id_gro_np2"] <= tr["theta_id_gro"])
    assert res.alignment is not None and res.alignment.counts.sum() > 0
