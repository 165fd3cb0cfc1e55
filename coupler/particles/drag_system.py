"""The LAMMPS side of a coupled run: particles with pair_style floc, Stokes drag from a
sampled fluid velocity, dumps and restarts.

Drag (paper eq. particle motion): F_d = -3 pi D_p mu (u_p - u_f) = -(m/tau_p)(u_p - u_f),
evaluated at every substep with the current particle velocity. Its fluid side
``+3 pi D_p mu u_f`` is carried by ``fix fluid all external pf/callback 1 1`` (its callback
sets it at every particle step); its particle side ``-3 pi D_p mu u_p`` by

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
at its predicted position x(t) + v(t) dt), evaluated at the middle of every substep; the
values travel with the atoms as per-atom properties ``d_ufx..`` and ``d_dux..``, so
migration between ranks within the fluid step is harmless. One LAMMPS ``run`` per fluid
step.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .engines import add_per_atom_doubles, engine_of, ghost_velocity_command, set_timestep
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
    aligned with the fluid's x slabs); ``drag`` "exact" or "explicit" (module docstring);
    ``log_path``: the instance's LAMMPS log, to which :meth:`advance` appends the runs it
    is asked to log (after the setup, nothing else is logged).
    Create the atoms with :meth:`create` (fresh start) or :meth:`from_restart`.
    """

    def __init__(self, lmp, pair: FlocPairStyle, d_p: float, rho_s: float, mu: float,
                 n_ranks: int, drag: str = "exact", log_path: str | None = None):
        if drag not in ("exact", "explicit"):
            raise ValueError(f"drag integration {drag!r}: must be 'exact' or 'explicit'")
        self.lmp, self.drag = lmp, drag
        self.pair = dataclasses.replace(pair, drag=(drag == "exact"))
        # pair floc (its diagnostics fix, pair_modify keywords), or LIGGGHTS' stock
        # granular peer (coupler.particles.stock_granular), which has neither
        self.floc = isinstance(pair, FlocPairStyle)
        if not self.floc and drag != "explicit":
            raise ValueError("the stock granular model integrates no drag: use drag 'explicit'")
        self.d_p, self.rho_s, self.mu, self.n_ranks = d_p, rho_s, mu, n_ranks
        self.mass = float(sphere_mass(d_p, rho_s))
        self.gamma = 3.0 * math.pi * d_p * mu          # Stokes resistance 3 pi D mu
        self.tau_p = self.mass / self.gamma
        self.dt_p = None
        self.needs_setup = True
        self.log_path = log_path
        self._step0, self._n_sub = 0, 1          # the fluid step under way (the callback's s)
        self.restored = False         # built by from_restart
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
        self._define_thermo()
        self.dt_p = dt_p

    def _define_thermo(self) -> None:
        """The sampled log's columns: kinetic energies, the largest overlap and the implicit
        resistance solve (fix FLOC_RESISTANCE, docs/pair_floc.md "Diagnostics"); LIGGGHTS
        names the columns by their quantities (it has no ``colname``); the stock granular
        model logs the energies only."""
        self.lmp.commands_list(["compute ke all ke", "compute erot all erotate/sphere"])
        if not self.floc:
            self.lmp.commands_list(["thermo_style custom step time c_ke c_erot",
                                    "thermo_modify norm no", "thermo 0"])
            return
        self.lmp.command("thermo_style custom step time c_ke c_erot f_FLOC_RESISTANCE[9] "
                         "f_FLOC_RESISTANCE[3] f_FLOC_RESISTANCE[1] f_FLOC_RESISTANCE[6]")
        if engine_of(self.lmp) == "liggghts":
            self.lmp.command("thermo_modify norm no")
        else:
            self.lmp.command(
                "thermo_modify norm no colname c_ke KE colname c_erot KE_rot "
                "colname f_FLOC_RESISTANCE[9] overlap_max colname f_FLOC_RESISTANCE[3] "
                "lub_pairs colname f_FLOC_RESISTANCE[1] cg_iterations "
                "colname f_FLOC_RESISTANCE[6] collisions")
        self.lmp.command("thermo 0")

    def from_restart(self, path: str, dt_p: float, n_sub: int, forces_saved: bool,
                     time: float | None = None) -> None:
        """Continue from a restart file written by :meth:`write_restart`. With
        ``forces_saved`` (restarts written by this version) the first setup keeps the
        restart's forces, so the run continues exactly as the uninterrupted one. ``time``:
        the particle time at the restart (:meth:`time`), which LIGGGHTS' restart files do
        not keep (LAMMPS' do)."""
        lmp = self.lmp
        cut = self.pair.cutoff(self.d_p) + 0.5 * self.d_p
        lmp.commands_list([
            f"processors {self.n_ranks} 1 1", f"read_restart {path}", ghost_velocity_command(lmp),
            f"neighbor {0.5 * self.d_p:.17g} bin",
            f"neigh_modify every 1 delay 0 check yes binsize {2 * cut:.17g}",
            f"timestep {dt_p:.17g}", "fix integrate all nve/sphere"])
        if not self.floc:
            lmp.commands_list(self.pair.commands())      # its material constants are fixes
        self._add_fixes(n_sub)
        if engine_of(lmp) == "liggghts":
            if time is None:
                raise ValueError("a LIGGGHTS restart needs the particle time it was written at")
            lmp.set_time(time)
        self.dt_p = dt_p
        self.injected = True          # d_uf of the last step, restored by fix property/atom
        self.restored = True
        self.restore_forces = forces_saved

    def _add_fixes(self, n_sub: int) -> None:
        # Exact restarts: the lists are rebuilt at every fluid step (every n_sub steps, on a
        # grid of steps shared by a run and its restarts: checkpoints are written right after
        # a rebuild, and a restart's setup rebuilds at the same step), atoms are not re-sorted
        # (a restart's setup would sort them at a step where the run does not), and the
        # forces of the last step travel in the restart (d_fs*, d_ts*)
        lmp = self.lmp
        lmp.command(f"fix {FLUID_FIX} all external pf/callback 1 1")
        add_per_atom_doubles(lmp, "ufluid", ("d_ufx", "d_ufy", "d_ufz", "d_dux", "d_duy", "d_duz"))
        add_per_atom_doubles(lmp, "lastforce", SAVED_FORCES)
        cmds = [f"pair_modify reneighbor {n_sub}"] if self.floc else []
        cmds.append("atom_modify sort 0 0.0")
        if self.drag == "explicit":
            cmds.append(f"fix {DRAG_FIX} all viscous {self.gamma:.17g}")
        lmp.commands_list(cmds)
        lmp.set_fix_external_callback(FLUID_FIX, self._external_force)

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
        linear time interpolation, its change du over the fluid step; fix external's
        callback turns them into the force 3 pi D mu u_f(t) at every step."""
        lmp = self.lmp
        if dt_p != self.dt_p:
            set_timestep(lmp, dt_p)
            self.dt_p = dt_p
        nlocal = lmp.extract_global("nlocal")
        if nlocal:
            for k in range(3):
                lmp.numpy.extract_atom(("d_ufx", "d_ufy", "d_ufz")[k])[:nlocal] = u_f[:, k]
                lmp.numpy.extract_atom(("d_dux", "d_duy", "d_duz")[k])[:nlocal] = (
                    0.0 if du is None else du[:, k])
        self.injected = True

    def _external_force(self, caller, ntimestep, nlocal, tag, x, fext) -> None:
        """fix external's callback (every step, the setup's force evaluation included):
        3 pi D mu (u_f - (1 - s) du) with s = (k + 1/2)/n_sub in substep k of the fluid
        step (the middle of the substep; the setup takes the first's), from the per-atom
        properties, which migrate with the atoms. du = 0 when u_f is held."""
        if not nlocal:
            return
        k = max(ntimestep - self._step0 - 1, 0)
        s = (k + 0.5) / self._n_sub
        lmp = self.lmp
        for c in range(3):
            uf = lmp.numpy.extract_atom(("d_ufx", "d_ufy", "d_ufz")[c])[:nlocal]
            du = lmp.numpy.extract_atom(("d_dux", "d_duy", "d_duz")[c])[:nlocal]
            fext[:, c] = self.gamma * (uf - (1.0 - s) * du)

    def _first_setup(self) -> None:
        """The setup of the first run of this instance. After a restart that carries its
        forces, the setup keeps the forces and the implicit solver's state (``pair_modify
        setup keep``) and the forces of the last step are put back: the first step is the
        uninterrupted run's. Otherwise (a fresh start, an older restart) the setup
        evaluates every force with the injected fluid velocity."""
        lmp = self.lmp
        keep = ["pair_modify setup keep"] if self.restore_forces and self.floc else []
        if self.restored:
            # a restart's pair creates fix FLOC_RESISTANCE at its first init: the thermo
            # style that names it comes after a first setup, and a second one takes it in
            lmp.commands_list(keep + ["run 0 post no"])
            self._define_thermo()
        lmp.commands_list(keep + ["run 0 post no"] + (["pair_modify setup solve"] if self.floc else []))
        if self.restore_forces:
            nlocal = lmp.extract_global("nlocal")
            f, torque = lmp.numpy.extract_atom("f"), lmp.numpy.extract_atom("torque")
            for k, name in enumerate(SAVED_FORCES):
                target = f if k < 3 else torque
                target[:nlocal, k % 3] = lmp.numpy.extract_atom(name)[:nlocal]
        self.needs_setup = False
        if self.log_path:
            lmp.command("log none")       # from here on only the sampled steps are logged

    def advance(self, n_sub: int, linear: bool = False, log: str | None = None) -> None:
        """n_sub particle steps (one LAMMPS run) with the injected fluid velocity held or,
        ``linear``, varied linearly over the fluid step (the callback's s). Only the first
        run of the instance does LAMMPS' setup (:meth:`_first_setup`); later ones skip it
        (``pre no``): checkpoints do not change the trajectory. ``log``: a line for
        log.lammps, which then gets this run's thermo output (the others are not logged)."""
        lmp = self.lmp
        self._step0 = lmp.extract_global("ntimestep")
        self._n_sub = n_sub
        if self.needs_setup:
            self._first_setup()
        if log and self.log_path:
            lmp.commands_list([f"log {self.log_path} append", f'print "{log}"'])
        lmp.command(f"run {n_sub} pre no post no")
        if log and self.log_path:
            lmp.command("log none")

    # ---- output --------------------------------------------------------------------
    def write_dump(self, path: str) -> None:
        """One frame: ``id type radius x y z vx vy vz d_ufx d_ufy d_ufz mass`` with the time
        (on LIGGGHTS, whose dumps cannot name these columns, written here in the same
        format)."""
        if engine_of(self.lmp) == "liggghts":
            self._write_dump_text(path)
            return
        self.lmp.command(f"write_dump all custom {path} {DUMP_COLUMNS} modify time yes "
                         f"sort id format float %.10g")

    def _write_dump_text(self, path: str) -> None:
        """The frame of :meth:`write_dump` written from the atoms' arrays (one rank)."""
        lmp = self.lmp
        nlocal = lmp.extract_global("nlocal")
        order = np.argsort(np.array(lmp.numpy.extract_atom("id")[:nlocal]))
        cols = [np.array(lmp.numpy.extract_atom(n)[:nlocal])[order]
                for n in ("id", "type", "radius")]
        for n in ("x", "v"):
            a = np.array(lmp.numpy.extract_atom(n)[:nlocal])[order]
            cols += [a[:, 0], a[:, 1], a[:, 2]]
        cols += [np.array(lmp.numpy.extract_atom(n)[:nlocal])[order]
                 for n in ("d_ufx", "d_ufy", "d_ufz", "rmass")]
        box = [(lmp.extract_global(f"box{a}lo"), lmp.extract_global(f"box{a}hi")) for a in "xyz"]
        head = [f"ITEM: TIME\n{self.time():.16g}",                  # as LAMMPS writes it
                f"ITEM: TIMESTEP\n{lmp.extract_global('ntimestep')}",
                f"ITEM: NUMBER OF ATOMS\n{nlocal}", "ITEM: BOX BOUNDS pp pp pp"]
        head += [f"{lo:.16e} {hi:.16e}" for lo, hi in box]
        head.append("ITEM: ATOMS " + DUMP_COLUMNS)
        fmt = " ".join(["%d", "%d"] + ["%.10g"] * 11)
        with open(path, "w") as f:
            f.write("\n".join(head) + "\n")
            np.savetxt(f, np.column_stack(cols), fmt=fmt)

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
        return resistance_diagnostics(self.lmp) if self.floc else {}

    def gather(self, name: str) -> np.ndarray:
        """Per-atom array of all atoms ordered by ID (on every rank)."""
        return gather_by_id(self.lmp, name)

    def time(self) -> float:
        return float(self.lmp.extract_global("atime")) + (
            self.lmp.extract_global("ntimestep") - self.lmp.extract_global("atimestep")) * self.dt_p
