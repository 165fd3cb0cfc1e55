"""The LAMMPS side of a coupled run: particles with pair_style floc, Stokes drag from a
sampled fluid velocity, dumps and restarts.

Drag (paper eq. particle motion): F_d = -3 pi D_p mu (u_p - u_f) = -(m/tau_p)(u_p - u_f),
evaluated at every substep with the current particle velocity. Its fluid side
``+3 pi D_p mu u_f`` is carried by ``fix fluid all external pf/array 1`` (refreshed every fluid
step); its particle side ``-3 pi D_p mu u_p`` by

* ``drag = "exact"`` (default): ``pair_style floc ... drag yes``: the pair's implicit step
  (fix floc/resistance) integrates the drag exactly over every substep together with every
  other force, ``u <- e^(-h) u + (1 - e^(-h)) (u_f + F tau_p/m)``, h = dt_p/tau_p, and solves
  it jointly with the lubrication: the right exponential relaxation and the right terminal
  slip ``F tau_p/m`` under a sustained force F (cohesion, contacts, lubrication), stable for
  any tau_p/dt_p;
* ``drag = "explicit"``: ``fix drag all viscous 3 pi D_p mu``, forward Euler on the half-step
  velocities (unstable for dt_p/tau_p > 2; kept to show that boundary).

Over a fluid step the fluid velocity is either held at the sampled u_f (``held``) or varied
linearly from u_f - du to u_f (``linear``: u_f(t) at the particle's position x(t), u_f(t+dt)
at its predicted position x(t) + v(t) dt), refreshed at every substep; the values travel with the atoms as per-atom properties
``d_ufx..`` and ``d_dux..``, so migration between ranks within the fluid step is harmless.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .floc_system import FlocPairStyle, build_spheres, gather_by_id, sphere_mass

FLUID_FIX = "fluid"
DRAG_FIX = "drag"
DUMP_COLUMNS = "id type radius x y z vx vy vz d_ufx d_ufy d_ufz mass"   # u_f at the step's end
SAVED_FORCES = ("d_fsx", "d_fsy", "d_fsz", "d_tsx", "d_tsy", "d_tsz")   # f, torque of the last step


class DragParticles:
    """Monodisperse cohesive particles in LAMMPS driven by a sampled fluid velocity.

    Parameters: ``lmp`` a fresh LAMMPS instance; ``pair`` the pair style (its ``drag``
    keyword is set from ``drag``); ``d_p``, ``rho_s`` diameter and density ratio; ``mu``
    fluid viscosity (drag); ``n_ranks`` the MPI rank count (LAMMPS uses ``processors P 1 1``,
    aligned with the fluid's x slabs); ``drag`` "exact" or "explicit" (module docstring).
    Create the atoms with :meth:`create` (fresh start) or :meth:`from_restart`.
    """

    def __init__(self, lmp, pair: FlocPairStyle, d_p: float, rho_s: float, mu: float,
                 n_ranks: int, drag: str = "exact"):
        if drag not in ("exact", "explicit"):
            raise ValueError(f"drag integration {drag!r}: must be 'exact' or 'explicit'")
        self.lmp, self.drag = lmp, drag
        self.pair = dataclasses.replace(pair, drag=(drag == "exact"))
        self.d_p, self.rho_s, self.mu, self.n_ranks = d_p, rho_s, mu, n_ranks
        self.mass = float(sphere_mass(d_p, rho_s))
        self.gamma = 3.0 * math.pi * d_p * mu          # Stokes resistance 3 pi D mu
        self.tau_p = self.mass / self.gamma
        self.dt_p = None
        self.needs_setup = True
        self.restore_forces = False   # the first setup keeps the forces of a restart
        self.injected = False         # d_uf holds a sampled fluid velocity (see below)

    # ---- creation ------------------------------------------------------------------
    def create(self, positions: np.ndarray, dt_p: float, n_sub: int = 0) -> None:
        """Atoms at ``positions`` (N, 3), at rest, IDs 1..N; ``n_sub`` LAMMPS steps per
        fluid step (the neighbor lists are rebuilt at every fluid step, see
        :meth:`_add_fixes`; 0: only when atoms have moved half the skin)."""
        build_spheres(self.lmp, positions, self.d_p, self.rho_s, self.pair, dt_p,
                      skin=0.5 * self.d_p, processors=f"{self.n_ranks} 1 1")
        self._add_fixes(n_sub)
        self.dt_p = dt_p

    def from_restart(self, path: str, dt_p: float, n_sub: int, forces_saved: bool) -> None:
        """Continue from a LAMMPS restart file written by :meth:`write_restart`. With
        ``forces_saved`` (restarts written by this version) the first setup keeps the
        restart's forces, so the run continues exactly as the uninterrupted one."""
        lmp = self.lmp
        cut = self.pair.cutoff(self.d_p) + 0.5 * self.d_p
        lmp.commands_list([
            f"processors {self.n_ranks} 1 1", f"read_restart {path}", "comm_modify vel yes",
            f"neighbor {0.5 * self.d_p:.17g} bin",
            f"neigh_modify every 1 delay 0 check yes binsize {2 * cut:.17g}",
            f"timestep {dt_p:.17g}", "fix integrate all nve/sphere"])
        self._add_fixes(n_sub)
        self.dt_p = dt_p
        self.injected = True          # d_uf of the last step, restored by fix property/atom
        self.restore_forces = forces_saved

    def _add_fixes(self, n_sub: int) -> None:
        # Exact restarts: the lists are rebuilt at every fluid step (every n_sub steps, on a
        # grid of steps shared by a run and its restarts: checkpoints are written right after
        # a rebuild, and a restart's setup rebuilds at the same step), atoms are not re-sorted
        # (a restart's setup would sort them at a step where the run does not), and the
        # forces of the last step travel in the restart (d_fs*, d_ts*)
        cmds = [f"fix {FLUID_FIX} all external pf/array 1",
                "fix ufluid all property/atom d_ufx d_ufy d_ufz d_dux d_duy d_duz",
                "fix lastforce all property/atom " + " ".join(SAVED_FORCES),
                f"pair_modify reneighbor {n_sub}", "atom_modify sort 0 0.0"]
        if self.drag == "explicit":
            cmds.append(f"fix {DRAG_FIX} all viscous {self.gamma:.17g}")
        self.lmp.commands_list(cmds)

    # ---- per fluid step ------------------------------------------------------------
    def local_state(self):
        """Positions (nlocal, 3) and diameters (nlocal,) of the atoms owned by this rank."""
        nlocal = self.lmp.extract_global("nlocal")
        x = np.array(self.lmp.numpy.extract_atom("x")[:nlocal])
        d = 2.0 * np.array(self.lmp.numpy.extract_atom("radius")[:nlocal])
        return x, d

    def local_velocities(self) -> np.ndarray:
        """Velocities (nlocal, 3) of the atoms owned by this rank, in local order."""
        nlocal = self.lmp.extract_global("nlocal")
        return np.array(self.lmp.numpy.extract_atom("v")[:nlocal])

    def fluid_velocity_at_step_start(self) -> np.ndarray | None:
        """The fluid velocity each owned atom saw at the end of the last fluid step (local
        order), or None before the first injection of this instance's atoms (then the caller
        samples it). The per-atom ``d_uf`` values travel with the atoms and are restored
        from restart files."""
        if not self.injected:
            return None
        nlocal = self.lmp.extract_global("nlocal")
        return np.stack([np.array(self.lmp.numpy.extract_atom(n)[:nlocal])
                         for n in ("d_ufx", "d_ufy", "d_ufz")], axis=1)

    def set_fluid_velocity(self, u_f: np.ndarray, dt_p: float, du: np.ndarray | None = None) -> None:
        """Inject the fluid velocity sampled at the owned atoms (local order) and set the
        particle step dt_p: updates the per-atom u_f (dumped as d_ufx d_ufy d_ufz) and, for
        linear time interpolation, the change du over the fluid step, and the external force
        3 pi D mu u_f."""
        lmp = self.lmp
        if dt_p != self.dt_p:
            lmp.command(f"timestep {dt_p:.17g}")
            self.dt_p = dt_p
        gamma = self.gamma
        nlocal = lmp.extract_global("nlocal")
        if nlocal:
            for k in range(3):
                lmp.numpy.extract_atom(("d_ufx", "d_ufy", "d_ufz")[k])[:nlocal] = u_f[:, k]
                lmp.numpy.extract_atom(("d_dux", "d_duy", "d_duz")[k])[:nlocal] = (
                    0.0 if du is None else du[:, k])
            lmp.numpy.fix_external_get_force(FLUID_FIX)[:nlocal] = gamma * u_f
        self.injected = True

    def _set_external_fraction(self, s: float) -> None:
        """External force 3 pi D mu (u_f - (1 - s) du) from the per-atom properties."""
        lmp = self.lmp
        nlocal = lmp.extract_global("nlocal")
        if not nlocal:
            return
        fext = lmp.numpy.fix_external_get_force(FLUID_FIX)
        for k in range(3):
            uf = lmp.numpy.extract_atom(("d_ufx", "d_ufy", "d_ufz")[k])[:nlocal]
            du = lmp.numpy.extract_atom(("d_dux", "d_duy", "d_duz")[k])[:nlocal]
            fext[:nlocal, k] = self.gamma * (uf - (1.0 - s) * du)

    def _run(self, n: int) -> None:
        if self.needs_setup:
            self.lmp.command(f"run {n} post no")
            self.needs_setup = False
        else:
            self.lmp.command(f"run {n} pre no post no")

    def _first_setup(self) -> None:
        """The setup of the first run of this instance. LAMMPS' setup can reallocate the
        array of fix external: a setup of its own settles it (the caller writes the force
        again). After a restart that carries its forces, that setup keeps the forces and the
        implicit solver's state (``pair_modify setup keep``) and the forces of the last step
        are put back, so no further setup is needed: the first step is the uninterrupted
        run's. Otherwise (a fresh start, an older restart) the first run sets up again with
        the injected fluid velocity."""
        lmp = self.lmp
        if not self.restore_forces:
            lmp.command("run 0 post no")
            return
        lmp.commands_list(["pair_modify setup keep", "run 0 post no", "pair_modify setup solve"])
        nlocal = lmp.extract_global("nlocal")
        f, torque = lmp.numpy.extract_atom("f"), lmp.numpy.extract_atom("torque")
        for k, name in enumerate(SAVED_FORCES):
            target = f if k < 3 else torque
            target[:nlocal, k % 3] = lmp.numpy.extract_atom(name)[:nlocal]
        self.needs_setup = False

    def advance(self, n_sub: int, linear: bool = False) -> None:
        """n_sub particle steps with the injected fluid velocity held (one LAMMPS run) or,
        ``linear``, refreshed at the middle of every substep (n_sub runs of one step). Only
        the first run of the instance does LAMMPS' setup (:meth:`_first_setup`); later ones
        skip it (``pre no``): checkpoints do not change the trajectory."""
        if self.needs_setup:
            self._first_setup()
            self._set_external_fraction(0.5 / n_sub if linear else 1.0)
        if not linear:
            self._run(n_sub)
            return
        for k in range(n_sub):
            self._set_external_fraction((k + 0.5) / n_sub)
            self._run(1)

    # ---- output --------------------------------------------------------------------
    def write_dump(self, path: str) -> None:
        """One frame: ``id type radius x y z vx vy vz d_ufx d_ufy d_ufz mass`` with the time."""
        self.lmp.command(f"write_dump all custom {path} {DUMP_COLUMNS} modify time yes "
                         f"sort id format float %.10g")

    def write_restart(self, path: str) -> None:
        """LAMMPS restart file with the forces and torques of the last step (d_fs*, d_ts*),
        which :meth:`from_restart` puts back. Written at a fluid-step boundary, right after
        the neighbor-list rebuild of that step, it leaves the run undisturbed."""
        lmp = self.lmp
        nlocal = lmp.extract_global("nlocal")
        f, torque = lmp.numpy.extract_atom("f"), lmp.numpy.extract_atom("torque")
        if nlocal:
            for k, name in enumerate(SAVED_FORCES):
                lmp.numpy.extract_atom(name)[:nlocal] = (f if k < 3 else torque)[:nlocal, k % 3]
        lmp.command(f"write_restart {path}")

    def contact_diagnostics(self) -> dict:
        """Diagnostics of pair floc's contacts and implicit resistance solve (the global vector
        of fix FLOC_RESISTANCE, docs/pair_floc.md), over all ranks."""
        from .floc_system import resistance_diagnostics
        return resistance_diagnostics(self.lmp)

    def gather(self, name: str) -> np.ndarray:
        """Per-atom array of all atoms ordered by ID (on every rank)."""
        return gather_by_id(self.lmp, name)

    def time(self) -> float:
        return float(self.lmp.extract_global("atime")) + (
            self.lmp.extract_global("ntimestep") - self.lmp.extract_global("atimestep")) * self.dt_p
