"""Build LAMMPS particle systems that use ``pair_style floc``.

:class:`FlocPairStyle` holds the pair-style keywords (one place for their defaults and
their LAMMPS spelling); :func:`build_spheres` creates a box of spheres with given
diameters, densities and velocities in a LAMMPS instance, ready for ``fix nve/sphere``.
Units are the paper's dimensionless ones (``units lj``): box edge 1, fluid density 1,
``mu = 1/Re``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import constants
from .engines import engine_of, ghost_velocity_command


@dataclass
class FlocPairStyle:
    """Keywords of ``pair_style floc`` and the single cohesive number of one particle type.

    mu : fluid dynamic viscosity (= 1/Re), >= 0
    tc : contact duration T_c (time units)
    edry, friction : dry restitution coefficient and Coulomb friction coefficient
    zmin, hco, hlub : roughness, cohesion range and lubrication range as fractions of the
        pair's mean diameter
    lubrication : "stable", "explicit" or "off"; lubtangential : tangential lubrication on/off
    overlap : bound of rigid contacts, a fraction of the mean diameter (0: the paper's
        calibration alone, ``overlap off``)
    fref : reference load of the static stiffness floor (force units; None: Co)
    drag : Stokes drag of every sphere integrated with the lubrication (``drag yes``)
    tolerance : relative residual of the implicit lubrication solve
    co : cohesive number Co (force units) for type pair 1 1
    """

    mu: float
    tc: float
    edry: float = constants.E_DRY
    friction: float = constants.FRICTION
    zmin: float = constants.ZETA_MIN
    hco: float = constants.H_CO
    hlub: float = constants.H_LUB
    lubrication: str = "stable"
    lubtangential: bool = True
    overlap: float = constants.OVERLAP
    fref: float | None = None
    drag: bool = False
    tolerance: float = constants.RESISTANCE_TOLERANCE
    co: float = 0.0

    def commands(self) -> list[str]:
        """The ``pair_style`` and ``pair_coeff`` commands."""
        words = [f"pair_style floc mu {self.mu:.17g} tc {self.tc:.17g} edry {self.edry:.17g}",
                 f"friction {self.friction:.17g} zmin {self.zmin:.17g} hco {self.hco:.17g}",
                 f"hlub {self.hlub:.17g} lubrication {self.lubrication}",
                 f"lubtangential {'yes' if self.lubtangential else 'no'}",
                 f"overlap {self.overlap:.17g}" if self.overlap > 0 else "overlap off"]
        if self.fref is not None:
            words.append(f"fref {self.fref:.17g}")
        words.append(f"drag {'yes' if self.drag else 'no'} tolerance {self.tolerance:.17g}")
        return [" ".join(words), f"pair_coeff * * {self.co:.17g}"]

    def cutoff(self, d_max: float) -> float:
        """Largest centre distance at which two spheres of diameter ``d_max`` interact."""
        return d_max * (1.0 + max(self.hco, self.hlub))


def sphere_mass(d, rho):
    """Mass pi rho d^3 / 6 of spheres of diameter ``d`` and density ``rho``."""
    return np.pi * np.asarray(rho) * np.asarray(d) ** 3 / 6.0


def build_spheres(lmp, x, d, rho, pair: FlocPairStyle, dt: float, v=None, omega=None,
                  box=(1.0, 1.0, 1.0), periodic=True, skin: float | None = None,
                  processors: str | None = None, integrate: bool = True) -> None:
    """Create ``len(x)`` spheres in a fresh LAMMPS instance ``lmp``.

    x : (N, 3) positions; d : diameters (N,) or scalar; rho : densities (N,) or scalar
    v, omega : (N, 3) initial velocities and angular velocities (default zero)
    box : box edge lengths, origin at 0; periodic : ``boundary p p p`` or ``f f f``
    skin : neighbor skin (default: one largest diameter, which keeps rebuilds rare)
    processors : e.g. ``"2 1 1"`` to align the domain decomposition with fluid slabs
    integrate : add ``fix integrate all nve/sphere``
    Atom IDs are 1..N in the order of ``x``.
    """
    x = np.ascontiguousarray(x, dtype=float).reshape(-1, 3)
    n = len(x)
    d = np.broadcast_to(np.asarray(d, dtype=float), (n,)).copy()
    rho = np.broadcast_to(np.asarray(rho, dtype=float), (n,)).copy()
    if np.any(d <= 0):
        raise ValueError(f"sphere diameters must be positive (smallest given: {d.min()})")
    if np.any(rho <= 0):
        raise ValueError(f"sphere densities must be positive (smallest given: {rho.min()})")
    v = np.zeros((n, 3)) if v is None else np.asarray(v, dtype=float).reshape(n, 3)
    omega = np.zeros((n, 3)) if omega is None else np.asarray(omega, dtype=float).reshape(n, 3)
    skin = float(d.max()) if skin is None else skin

    bnd = "p p p" if periodic else "f f f"
    cmds = ["units lj", "atom_style sphere", "atom_modify map array", f"boundary {bnd}",
            ghost_velocity_command(lmp)]
    if processors:
        cmds.append(f"processors {processors}")
    cmds += [f"region box block 0 {box[0]:.17g} 0 {box[1]:.17g} 0 {box[2]:.17g}",
             "create_box 1 box"]
    lmp.commands_list(cmds)
    lmp.create_atoms(n, list(range(1, n + 1)), [1] * n, x.ravel().tolist())
    nlocal = lmp.extract_global("nlocal")
    tag = lmp.numpy.extract_atom("id")[:nlocal]
    idx = tag - 1
    lmp.numpy.extract_atom("radius")[:nlocal] = 0.5 * d[idx]
    lmp.numpy.extract_atom("rmass")[:nlocal] = sphere_mass(d[idx], rho[idx])
    lmp.numpy.extract_atom("v")[:nlocal] = v[idx]
    lmp.numpy.extract_atom("omega")[:nlocal] = omega[idx]
    # bin size of ~2 cutoffs: the default (half the neighbor cutoff) is far too fine for
    # dilute suspensions
    cut = pair.cutoff(float(d.max())) + skin
    lmp.commands_list(pair.commands() + [
        f"neighbor {skin:.17g} bin",
        f"neigh_modify every 1 delay 0 check yes binsize {2 * cut:.17g}",
        f"timestep {dt:.17g}",
    ])
    if integrate:
        lmp.command("fix integrate all nve/sphere")


#: the global vector of fix FLOC_RESISTANCE (created by pair floc), in order
RESISTANCE_DIAGNOSTICS = ("cg_iterations", "cg_iterations_max", "lubricated_pairs",
                          "cg_residual", "cg_unconverged", "collisions", "collisions_capped",
                          "shortest_collision_steps", "largest_overlap", "fastest_impact",
                          "cg_iterations_total", "cg_solves")


def resistance_diagnostics(lmp) -> dict:
    """Contact and implicit-solve diagnostics of pair floc, over all ranks, by the names of
    :data:`RESISTANCE_DIAGNOSTICS` (docs/pair_floc.md, "Diagnostics"); ``cg_iterations_mean``
    is added. Valid after a run."""
    out = {k: float(lmp.extract_fix("FLOC_RESISTANCE", 0, 1, i))
           for i, k in enumerate(RESISTANCE_DIAGNOSTICS)}
    out["cg_iterations_mean"] = (out["cg_iterations_total"] / out["cg_solves"]
                                 if out["cg_solves"] else 0.0)
    return out


def gather_by_id(lmp, name: str) -> np.ndarray:
    """Per-atom array ``name`` ("x", "v", "omega", ...) of all atoms, ordered by atom ID.

    Works in parallel runs (every rank gets the full array; a LIGGGHTS instance is one rank
    of its own)."""
    from mpi4py import MPI

    comm = MPI.COMM_SELF if engine_of(lmp) == "liggghts" else MPI.COMM_WORLD
    nlocal = lmp.extract_global("nlocal")
    tag = np.array(lmp.numpy.extract_atom("id")[:nlocal])
    val = np.array(lmp.numpy.extract_atom(name)[:nlocal])
    tags = np.concatenate(comm.allgather(tag))
    vals = np.concatenate(comm.allgather(val))
    order = np.argsort(tags)
    return vals[order]
