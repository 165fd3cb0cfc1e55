"""Initial particle positions in the periodic unit box, and a LAMMPS data file for them.

The coupled runs start from particles at rest, placed at random with no two surfaces
closer than a minimum gap (default the cohesion range ``h_co = 0.05 D_p`` of
``eq:cohesive force``, with ``D_p`` the mean diameter), so no pair
starts inside the range of cohesion, lubrication or contact.

Method: random sequential addition (RSA) in rounds. Each round proposes a position for
every particle still unplaced (largest first, which helps polydisperse sets), rejects
proposals closer than the gap to an already placed particle (``scipy.spatial.cKDTree``
with ``boxsize``: minimum-image distances) and then, greedily in particle order,
proposals too close to an earlier proposal of the same round. RSA of equal spheres
cannot exceed the jamming fraction 0.3841 (Torquato, Uche & Stillinger, Phys. Rev. E 74,
061308, 2006) of the gap-inflated spheres; that is refused at once, and slow progress below
it ends with an error after a bounded number of proposals.
"""
from __future__ import annotations


import numpy as np
from scipy.spatial import cKDTree

from ..atomic_files import write_text_atomic
from ..config import constants

RSA_JAMMING_FRACTION = 0.3841  # equal spheres in 3-D (Torquato et al. 2006)
H_CO_OVER_DP = constants.H_CO  # cohesion range h_co / D_p (paper, below eq:cohesive force)


def check_diameters(diameters) -> np.ndarray:
    """Return ``diameters`` (L0) as a float array, refusing non-finite or non-positive values."""
    d = np.atleast_1d(np.asarray(diameters, dtype=float))
    bad = ~np.isfinite(d) | (d <= 0)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"particle diameters must be positive and finite; "
                         f"particle {i} has D_p = {d[i]!r}")
    return d


def _check_diameters(diameters) -> np.ndarray:
    d = check_diameters(diameters)
    if d.ndim != 1 or d.size == 0:
        raise ValueError("diameters must be a non-empty 1-D array (one per particle)")
    return d


def volume_fraction(diameters, box: float = 1.0) -> float:
    """Solid volume fraction ``sum(pi D^3 / 6) / box^3`` (dimensionless)."""
    d = _check_diameters(diameters)
    return float(np.pi * np.sum(d ** 3) / 6.0 / box ** 3)


def count_for_volume_fraction(phi: float, diameter: float, box: float = 1.0) -> int:
    """Number of equal spheres of ``diameter`` (L0) giving volume fraction ``phi``, rounded
    (paper: 10,000 spheres of 0.008 give 0.268%)."""
    if not 0 < phi < 1:
        raise ValueError(f"volume fraction phi = {phi!r} must be in (0, 1)")
    d = float(_check_diameters(diameter)[0])
    return int(round(phi * box ** 3 / (np.pi * d ** 3 / 6.0)))


def place_particles(diameters, min_gap: float | None = None, seed: int = 0,
                    box: float = 1.0, max_proposals: int | None = None) -> np.ndarray:
    """Random positions in ``[0, box)^3`` (periodic) with surface gaps >= ``min_gap``.

    Parameters
    ----------
    diameters : (n,) sphere diameters (L0); a polydisperse set is fine.
    min_gap : smallest allowed surface gap ``|x_i - x_j| - (D_i + D_j)/2`` under periodic
        images (L0); default ``h_co = 0.05 * mean(D)``.
    seed : seed of the numpy random generator; the same seed gives the same positions.
    box : box edge (L0).
    max_proposals : bound on proposals before giving up (default ``200 n + 10^4``).

    Returns (n, 3) positions in the order of ``diameters``.
    Raises ``ValueError`` for bad inputs or a volume fraction beyond what random sequential
    addition can reach, ``RuntimeError`` when the bound on proposals is exhausted.
    """
    d = _check_diameters(diameters)
    n = d.size
    gap = H_CO_OVER_DP * float(d.mean()) if min_gap is None else float(min_gap)
    if not (np.isfinite(gap) and gap >= 0):
        raise ValueError(f"min_gap = {min_gap!r} must be a finite number >= 0 (L0)")
    if not box > 0:
        raise ValueError(f"box = {box!r} must be > 0")
    reach = float(d.max()) + gap
    if reach >= 0.5 * box:
        raise ValueError(f"largest diameter + gap = {reach:.4g} must be < box/2 = "
                         f"{0.5 * box:.4g} (minimum-image distances)")
    phi_eff = volume_fraction(d + gap, box)
    if np.ptp(d) == 0 and phi_eff >= RSA_JAMMING_FRACTION:
        raise ValueError(
            f"cannot place {n} spheres of D = {d[0]:.4g} with gap {gap:.4g}: the volume "
            f"fraction of the gap-inflated spheres is {phi_eff:.3f} (solid fraction "
            f"{volume_fraction(d, box):.3f}), beyond the jamming fraction "
            f"{RSA_JAMMING_FRACTION} of random sequential addition")
    budget = 200 * n + 10_000 if max_proposals is None else int(max_proposals)

    rng = np.random.default_rng(seed)
    order = np.argsort(-d, kind="stable")     # largest first
    todo = order.copy()
    pos = np.empty((n, 3))
    placed = np.zeros(n, dtype=bool)
    proposals = 0
    while todo.size:
        if proposals + todo.size > budget:
            raise RuntimeError(
                f"placed only {placed.sum()} of {n} particles (solid fraction "
                f"{volume_fraction(d[placed], box) if placed.any() else 0:.4f} of "
                f"{volume_fraction(d, box):.4f} requested, gap {gap:.4g}) after "
                f"{proposals} proposals: too dense for random placement; lower the "
                f"volume fraction or the gap, or raise max_proposals")
        cand = rng.uniform(0.0, box, size=(todo.size, 3))
        cand = np.where(cand >= box, 0.0, cand)   # uniform() may round up to box
        proposals += todo.size
        ok = np.ones(todo.size, dtype=bool)
        ctree = cKDTree(cand, boxsize=box)
        if placed.any():
            pidx = np.flatnonzero(placed)
            ptree = cKDTree(pos[pidx], boxsize=box)
            pairs = ctree.sparse_distance_matrix(ptree, reach, output_type="ndarray")
            too_close = pairs["v"] < 0.5 * (d[todo[pairs["i"]]] + d[pidx[pairs["j"]]]) + gap
            ok[pairs["i"][too_close]] = False
        pairs = ctree.query_pairs(reach, output_type="ndarray")   # i < j, within the round
        if pairs.size:
            dist = _periodic_distance(cand[pairs[:, 0]], cand[pairs[:, 1]], box)
            close = dist < 0.5 * (d[todo[pairs[:, 0]]] + d[todo[pairs[:, 1]]]) + gap
            pairs = pairs[close]
            # greedy in proposal order: j loses to an earlier i that is itself kept; pairs
            # sorted by j so every i's fate is settled before it is consulted
            for i, j in pairs[np.argsort(pairs[:, 1], kind="stable")]:
                if ok[i]:
                    ok[j] = False
        pos[todo[ok]] = cand[ok]
        placed[todo[ok]] = True
        todo = todo[~ok]
    return pos


def floc_positions(n: int, d_p: float, per_floc: int, gap: float, seed: int = 0,
                   box: float = 1.0) -> np.ndarray:
    """Positions of ``n`` equal spheres of diameter ``d_p`` (L0) grouped into random flocs of
    ``per_floc`` (the last one smaller when ``per_floc`` does not divide ``n``), for timing
    the particle step once flocs have formed (`coupler plan`).

    Each floc grows by random attachment: a new sphere is put at surface gap ``gap`` (L0)
    from a random member, in a random direction, and kept where it is no closer than that
    to any other member, so every floc is a connected tree of bonds at ``gap`` with a few
    more near pairs. The flocs are then placed without overlap by :func:`place_particles`
    (each in a bounding sphere, ``h_co`` apart). Returns (n, 3) positions in
    ``[0, box)^3``, floc by floc."""
    if n < 1 or per_floc < 1:
        raise ValueError(f"n = {n} and per_floc = {per_floc} must be >= 1")
    if not (np.isfinite(gap) and gap >= 0):
        raise ValueError(f"gap = {gap!r} must be a finite number >= 0 (L0)")
    rng = np.random.default_rng(seed)
    bond = float(check_diameters(d_p)[0]) + gap      # centre distance of a bond
    sizes = [per_floc] * (n // per_floc) + ([n % per_floc] if n % per_floc else [])
    flocs = []
    for size in sizes:
        members = [np.zeros(3)]
        while len(members) < size:
            u = rng.standard_normal(3)
            cand = members[rng.integers(len(members))] + bond * u / np.linalg.norm(u)
            if np.min(np.linalg.norm(np.array(members) - cand, axis=1)) >= bond * (1 - 1e-12):
                members.append(cand)
        x = np.array(members)
        flocs.append(x - x.mean(axis=0))
    reach = max(float(np.max(np.linalg.norm(x, axis=1))) for x in flocs) + 0.5 * d_p
    centres = place_particles(np.full(len(flocs), 2 * reach), min_gap=H_CO_OVER_DP * d_p,
                              seed=seed, box=box)
    return np.mod(np.concatenate([c + x for c, x in zip(centres, flocs)]), box)


def _periodic_distance(a: np.ndarray, b: np.ndarray, box: float) -> np.ndarray:
    """Minimum-image distances between rows of ``a`` and ``b``."""
    dx = a - b
    dx -= box * np.round(dx / box)
    return np.sqrt(np.einsum("ij,ij->i", dx, dx))


def min_surface_gap(positions, diameters, box: float = 1.0) -> float:
    """Smallest surface gap over all pairs under periodic images (L0); inf for n < 2.

    The nearest-centre neighbours bound the answer from above by ``g0``; every pair that
    could beat it has centres closer than ``g0 + max(D)``, and those are all checked.
    """
    p = np.mod(np.asarray(positions, dtype=float), box)
    d = _check_diameters(diameters)
    if p.shape[0] < 2:
        return float("inf")
    tree = cKDTree(p, boxsize=box)
    dist, nn = tree.query(p, k=2)
    g0 = float(np.min(dist[:, 1] - 0.5 * (d + d[nn[:, 1]])))
    pairs = tree.query_pairs(max(g0 + float(d.max()), 0.0) * (1 + 1e-12),
                             output_type="ndarray")
    if not pairs.size:
        return g0
    dist = _periodic_distance(p[pairs[:, 0]], p[pairs[:, 1]], box)
    return float(min(g0, np.min(dist - 0.5 * (d[pairs[:, 0]] + d[pairs[:, 1]]))))


def write_lammps_data(path, positions, diameters, density, types=None, box: float = 1.0,
                      title: str = "particles placed by coupler.particles.placement") -> None:
    """Write a LAMMPS data file for ``atom_style sphere`` (``read_data`` reads it).

    Atoms lines are ``atom-ID atom-type diameter density x y z`` (LAMMPS ``atom_style
    sphere``; LAMMPS sets each mass to ``pi density D^3 / 6``). Units: lengths L0,
    density in rho_f (the density ratio ``rho_s``). IDs are 1..n in the given order; the
    box is ``[0, box)^3``. Written atomically (temporary file, fsync, rename).

    ``density`` : scalar or (n,); ``types`` : (n,) positive ints, default all 1.
    """
    p = np.asarray(positions, dtype=float)
    n = p.shape[0]
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"positions must have shape (n, 3), got {p.shape}")
    d = _check_diameters(np.broadcast_to(np.asarray(diameters, dtype=float), (n,)))
    rho = np.broadcast_to(np.asarray(density, dtype=float), (n,))
    if np.any(~np.isfinite(rho) | (rho <= 0)):
        raise ValueError("particle densities must be positive and finite")
    t = np.ones(n, dtype=np.int64) if types is None else \
        np.broadcast_to(np.asarray(types), (n,)).astype(np.int64)
    if np.any(t < 1):
        raise ValueError("atom types must be integers >= 1")
    if not np.all(np.isfinite(p)):
        raise ValueError("positions must be finite")
    p = np.mod(p, box)
    lines = [f"LAMMPS data file: {title}", "", f"{n} atoms", f"{int(t.max())} atom types", ""]
    lines += [f"0.0 {box:.17g} {lo} {hi}" for lo, hi in (("xlo", "xhi"), ("ylo", "yhi"),
                                                        ("zlo", "zhi"))]
    lines += ["", "Atoms # sphere", ""]
    lines += [f"{i + 1} {t[i]} {d[i]:.17g} {rho[i]:.17g} {p[i, 0]:.17g} {p[i, 1]:.17g} "
              f"{p[i, 2]:.17g}" for i in range(n)]
    write_text_atomic(path, "\n".join(lines) + "\n")
