"""Floc transitions (eq:PDF flocs 1-3) and big-floc growth episodes on hand-made frames."""
import numpy as np
import pytest
from analysis_dumpwriter import write_dump

from coupler.analysis import BigFlocGrowth, FlocTransitions, classify, fractions, open_dumps
from coupler.analysis.transitions import AD, BR, ID_GRO, ID_SHR

D = 0.008


def layout(groups, n, spacing_gap=0.0):
    """Positions for ``n`` particles: each group (list of particle indices) a straight chain
    at its own place in the box, particles not in a group far apart."""
    x = np.zeros((n, 3))
    placed = set()
    for g, members in enumerate(groups):
        start = np.array([0.05 + 0.11 * (g % 8), 0.05 + 0.11 * (g // 8), 0.5])
        for k, i in enumerate(members):
            x[i] = start + [k * (D + spacing_gap), 0.0, 0.0]
            placed.add(i)
    for m, i in enumerate(sorted(set(range(n)) - placed)):
        x[i] = [0.05 + 0.11 * (m % 8), 0.9, 0.05 + 0.11 * (m // 8)]
    return x


def test_one_floc_breaks_into_three_two_of_which_merge():
    # Frame a: A = 0..5 (6 particles), B = {6,7}, C = {8,9}, D = {10}, E = {11,12}.
    la = np.array([0, 0, 0, 0, 0, 0, 1, 1, 2, 2, 3, 4, 4])
    # Frame b: A -> {0,1}, {2,3}+B, {4,5}+C; D and E unchanged.  N_f stays 5.
    lb = np.array([0, 0, 1, 1, 2, 2, 1, 1, 2, 2, 3, 4, 4])
    d_f_a = np.array([6, 2, 2, 1, 2.0]) * D
    d_f_b = np.array([2, 4, 4, 1, 1.9]) * D            # E becomes more compact
    codes, dest = classify(la, lb, d_f_a, d_f_b)
    assert codes.tolist() == [BR, AD, AD, ID_GRO, ID_SHR]   # singleton: D_f constant -> gro
    assert dest.tolist() == [-1, 1, 2, 3, 4]
    th = fractions(codes, big=d_f_a > 3 * D, n_p=np.bincount(la))
    assert th["theta_id_gro"] == th["theta_id_shr"] == pytest.approx(1 / 5)
    assert th["theta_id_gro_np2"] == 0.0               # D's id,gro is a single particle's
    assert th["theta_id_shr_np2"] == pytest.approx(1 / 5)
    assert th["theta_br"] == pytest.approx(1 / 5)      # one break-up ...
    assert th["theta_ad"] == pytest.approx(2 / 5)      # ... but two additions (paper 4.2)
    assert th["theta_id"] == pytest.approx(2 / 5)
    assert th["theta_big"] == th["theta_big_br"] == pytest.approx(1 / 5)


def test_transitions_from_dump_frames(tmp_path):
    n = 13
    ga = [[0, 1, 2, 3, 4, 5], [6, 7], [8, 9], [11, 12]]
    gb = [[0, 1], [2, 3, 6, 7], [4, 5, 8, 9], [11, 12]]
    xa, xb = layout(ga, n), layout(gb, n)
    frames = [{"positions": xa, "time": 0.0}, {"positions": xa, "time": 1.5},
              {"positions": xb, "time": 3.0}]
    u = open_dumps(str(write_dump(tmp_path / "t.lammpstrj", frames)))
    tr = FlocTransitions(u, dT=3.0, eta=3 * D).run()
    tab = tr.results.table
    assert tab["t_start"].tolist() == [0.0] and tab["t_end"].tolist() == [3.0]
    assert tab["N_f_start"][0] == 5
    assert (tab["theta_br"][0], tab["theta_ad"][0], tab["theta_id"][0]) == pytest.approx(
        (0.2, 0.4, 0.4))
    # The same frames 1.5 apart pair (0, 1.5) and (1.5, 3.0).
    tab = FlocTransitions(u, dT=1.5).run().results.table
    assert tab["t_start"].tolist() == [0.0, 1.5]
    assert tab["theta_id"][0] == 1.0 and np.isnan(tab["theta_big"][0])
    # No frame 1.2 apart: nearest frames (1.5 apart) are paired, with a warning.
    with pytest.warns(UserWarning, match="differ from dT"):
        tab = FlocTransitions(u, dT=1.2).run().results.table
    assert (tab["t_end"] - tab["t_start"]).tolist() == [1.5, 1.5]


def test_fraction_identities_on_random_frames():
    rng = np.random.default_rng(5)
    for _ in range(20):
        n = 300
        la = rng.integers(0, 150, n)
        lb = np.where(rng.random(n) < 0.3, rng.integers(0, 150, n), la)
        la = np.unique(la, return_inverse=True)[1]
        lb = np.unique(lb, return_inverse=True)[1]
        d_f_a = rng.random(la.max() + 1)
        d_f_b = rng.random(lb.max() + 1)
        n_p = np.bincount(la)
        d_f_a[n_p == 1] = 0.1               # a single particle's D_f is its diameter
        d_f_b[np.bincount(lb) == 1] = 0.1
        codes, _ = classify(la, lb, d_f_a, d_f_b)
        th = fractions(codes, big=d_f_a > 0.5, n_p=n_p)
        assert th["theta_id"] + th["theta_ad"] + th["theta_br"] == pytest.approx(1, abs=1e-12)
        # a single particle that stays single is id,gro, never id,shr
        stays_single = np.count_nonzero((n_p == 1) & (codes == ID_GRO)) / n_p.size
        assert th["theta_id_gro"] - th["theta_id_gro_np2"] == pytest.approx(stays_single)
        assert th["theta_id_shr_np2"] == th["theta_id_shr"]
        assert stays_single > 0
        assert th["theta_id"] == pytest.approx(th["theta_id_gro"] + th["theta_id_shr"])
        assert (th["theta_big_br"] + th["theta_big_id_gro"] + th["theta_big_id_shr"]
                + th["theta_big_ad"]) == pytest.approx(th["theta_big"], abs=1e-12)


def test_big_floc_growth_episode(tmp_path):
    n = 8
    # eta = 2.5 D: a chain of 3 or more (D_f >= 3 D) is big.
    seq = [[[0, 1]],                 # t=0: small
           [[0, 1, 2]],              # t=1: big -> episode starts
           [[0, 1, 2, 3]],           # t=2: adds a particle, still big
           [[0, 1], [2, 3]],         # t=3: breaks -> episode of 3 - 1 = 2
           [[4, 5, 6, 7]]]           # t=4: new big floc, still running at the end (censored)
    frames = [{"positions": layout(g, n), "time": float(k)} for k, g in enumerate(seq)]
    u = open_dumps(str(write_dump(tmp_path / "g.lammpstrj", frames)))
    res = BigFlocGrowth(u, eta=2.5 * D).run().results
    ep = res.episodes
    done = ~ep["censored"]
    assert ep["duration"][done].tolist() == [2.0]
    assert BigFlocGrowth.REASONS[ep["reason"][done][0]] == "broken"
    assert res.mean_duration == 2.0
    assert ep["censored"].sum() == 1
    # it grew until it broke; the censored one has not stopped growing
    assert ep["growth"][done].tolist() == [2.0] and ep["growth_censored"].tolist() == [0, 1]
    assert res.mean_growth == 2.0


def test_big_floc_growth_ends_when_its_size_stops_growing(tmp_path):
    """Big at t = 1, grows at t = 2, keeps its size at t = 3 and 4, breaks at t = 5:
    Delta t_big,gro (continuous growth) = 3 - 1 = 2, big and whole for 5 - 1 = 4."""
    n = 6
    seq = [[[0, 1]], [[0, 1, 2]], [[0, 1, 2, 3]], [[0, 1, 2, 3]], [[0, 1, 2, 3]],
           [[0, 1], [2, 3]]]
    frames = [{"positions": layout(g, n), "time": float(k)} for k, g in enumerate(seq)]
    u = open_dumps(str(write_dump(tmp_path / "grow.lammpstrj", frames)))
    res = BigFlocGrowth(u, eta=2.5 * D).run().results
    ep = res.episodes
    assert ep["duration"].tolist() == [4.0] and ep["growth"].tolist() == [2.0]
    assert not ep["censored"][0] and not ep["growth_censored"][0]
    assert (res.mean_duration, res.mean_growth) == (4.0, 2.0)


def test_big_floc_that_shrinks_below_eta_ends_its_episode(tmp_path):
    n = 4
    big = layout([[0, 1, 2]], n, spacing_gap=1.5e-4)               # D_f = 3 D + 2 gaps
    compact = big.copy()
    compact[2] = compact[1] + [0.0, D, 0.0]                         # L-shape: D_f smaller
    frames = [{"positions": layout([], n), "time": 0.0}, {"positions": big, "time": 1.0},
              {"positions": compact, "time": 2.5}]
    u = open_dumps(str(write_dump(tmp_path / "s.lammpstrj", frames)))
    eta = 2.9 * D
    res = BigFlocGrowth(u, eta=eta).run().results
    ep = res.episodes
    assert ep["duration"].tolist() == [1.5] and not ep["censored"][0]
    assert BigFlocGrowth.REASONS[ep["reason"][0]] == "small"


def test_eta_required_for_big_flocs(tmp_path):
    u = open_dumps(str(write_dump(tmp_path / "e.lammpstrj",
                                  [{"positions": layout([], 3), "time": 0.0}])))
    with pytest.raises(ValueError, match="eta"):
        BigFlocGrowth(u, eta=None)
