"""Every table of the case format, in one place: [case], [fluid], [run] (``coupler
turbulence``), [particles] and [coupling] (``coupler run``). Defaults of the paper's
particles come from :mod:`coupler.config.constants`, as they do for the pair style and the
analysis.
"""
from __future__ import annotations

import os

from . import constants
from .schema import REQUIRED, SCHEMA, Case, CaseError, Key, Section, register_section

# keys that [run] (coupler turbulence) and [coupling] (coupler run) share
STATS_EVERY = Key(int, 10, "fluid steps", "fluid statistics (and spectra) sampling interval",
                  low=1)
THREADS = Key(int, 1, "-", "FFTW threads per rank (0: cores / ranks); more than 1 only pays "
                           "on an otherwise idle machine", low=0)


# ---- the fluid solver (paper section 3 and its table of single-phase runs) ---------------

def _check_grid_ranks(case: Case, n_ranks: int) -> None:
    """`[fluid] grid` must be a multiple of the MPI rank count (x-slab decomposition)."""
    n = case["fluid"]["grid"]
    if n % n_ranks:
        raise CaseError(f"{case.path or 'case'}: [fluid] grid = {n}: must be a multiple "
                        f"of the number of MPI ranks ({n_ranks})")


def _check_grid_even(case: Case, n_ranks: int) -> None:
    """`[fluid] grid` must be even (real-to-complex FFT with a Nyquist plane)."""
    n = case["fluid"]["grid"]
    if n % 2:
        raise CaseError(f"{case.path or 'case'}: [fluid] grid = {n}: must be even")


def _check_window(case: Case, n_ranks: int) -> None:
    """`[run] t_average_start` must lie before `[run] t_end`."""
    run = case.get("run")
    if run and run["t_average_start"] >= run["t_end"]:
        raise CaseError(f"{case.path or 'case'}: [run] t_average_start = "
                        f"{run['t_average_start']}: must be < t_end = {run['t_end']}")


register_section("case", Section(
    doc="Identification of the case (free text, copied into outputs).",
    keys={
        "name": Key(str, None, "-", "case name used in output files and plots "
                                    "(default: the file name)"),
        "description": Key(str, "", "-", "one-line description"),
        "reference": Key(str, "", "-", "where the parameters come from (paper table ...)"),
    }))

register_section("fluid", Section(
    doc="Forced homogeneous isotropic turbulence in the periodic unit box, "
        "pseudo-spectral (paper eq. fluid momentum conservation). "
        "Eswaran-Pope forcing of the modes 0 < |k| <= k_f k_0, k_0 = 2 pi.",
    keys={
        "Re": Key(float, REQUIRED, "-", "Reynolds number Re = U0 L0 / nu; nu = 1/Re",
                  low=0.0, low_inclusive=False),
        "D_s": Key(float, REQUIRED, "-", "forcing parameter D_s = sigma^2 T_L L0^4 / nu^3 "
                                         "(paper table 2)", low=0.0),
        "T_L": Key(float, 1.0, "T0", "time scale of the Ornstein-Uhlenbeck forcing",
                   low=0.0, low_inclusive=False),
        "k_f": Key(float, 2.3, "k_0", "forcing cut-off: modes with |n| <= k_f are forced "
                                      "(paper: 2.3)", low=1.0, high=8.0),
        "grid": Key(int, 128, "nodes per edge", "N: N^3 grid, h = 1/N (paper: 128)",
                    low=8, high=2048),
        "cfl": Key(float, 0.5, "-", "CFL number dt * max(|u|+|v|+|w|) / h of the "
                                    "adaptive step (paper: <= 0.5)",
                   low=0.0, high=0.5, low_inclusive=False),
        "dt_max": Key(float, 0.05, "T0", "upper bound of the adaptive step (resolves the "
                                         "forcing time scale T_L)",
                      low=0.0, low_inclusive=False),
        "dt_fixed": Key(float, None, "T0", "fixed step instead of the CFL rule (tests, "
                                           "studies); instability is detected and stops "
                                           "the run", low=0.0, low_inclusive=False),
        "seed": Key(int, 12345, "-", "seed of the forcing (and initial field) random "
                                     "numbers; identical for any rank count", low=0),
        "init": Key(str, "rest", "-", "initial velocity: fluid at rest, or a random "
                                      "solenoidal field of rms init_urms",
                    choices=("rest", "random")),
        "init_urms": Key(float, 0.01, "U0", "rms velocity of the random initial field",
                         low=0.0, low_inclusive=False),
    },
    checks=[_check_grid_even, _check_grid_ranks]))

register_section("run", Section(
    doc="Run control of `coupler turbulence`: duration, averaging window, output cadence.",
    keys={
        "t_end": Key(float, 100.0, "T0", "simulated end time", low=0.0,
                     low_inclusive=False),
        "t_average_start": Key(float, 50.0, "T0", "start of the stationary window over "
                                                  "which the summary is averaged", low=0.0),
        "stats_every": STATS_EVERY,
        "checkpoint_every": Key(float, 10.0, "T0", "checkpoint interval (0: only at the "
                                                   "end)", low=0.0),
        "snapshot_every": Key(float, 0.0, "T0", "velocity snapshot interval (0: only at "
                                                "the end)", low=0.0),
        "threads": THREADS,
        "mean_window": Key(float, 0.0, "T0", "also report statistics of the fluctuations "
                                             "about the point-wise time mean over "
                                             "consecutive windows of this length from "
                                             "t_average_start (keys *_fluct of the "
                                             "summary; 0: off); see docs/table2.md",
                           low=0.0),
    },
    checks=[_check_window]))



# ---- coupled runs: primary particles and coupling (paper section 2) --------------------
def _check_gaps(case: Case, n_ranks: int) -> None:
    """`[particles] zmin < hco` and `zmin < hlub < 0.5` (pair_style floc's limits)."""
    p = case["particles"]
    where = case.path or "case"
    if not p["zmin"] < p["hco"]:
        raise CaseError(f"{where}: [particles] zmin = {p['zmin']}: must be < hco = {p['hco']}")
    if not p["zmin"] < p["hlub"] < 0.5:
        raise CaseError(f"{where}: [particles] hlub = {p['hlub']}: must lie in "
                        f"(zmin = {p['zmin']}, 0.5)")


def _check_engine(case: Case, n_ranks: int) -> None:
    """`[particles] engine = "liggghts"` runs on one rank, its members in one thread;
    `pair = "stock"` runs on LIGGGHTS with rigid contacts and explicit drag."""
    p = case["particles"]
    where = case.path or "case"
    if p["pair"] == "stock":
        drag = case.get("coupling", {}).get("drag", "exact")
        if p["engine"] != "liggghts" or p["contact"] != "rigid" or drag != "explicit":
            raise CaseError(f"{where}: [particles] pair = \"stock\" (LIGGGHTS' granular model) "
                            f"needs engine = \"liggghts\" (not {p['engine']!r}), contact = "
                            f"\"rigid\" (its stiffness is the rigid contacts' floor; not "
                            f"{p['contact']!r}) and [coupling] drag = \"explicit\" (not "
                            f"{drag!r})")
    if p["engine"] != "liggghts":
        return
    if n_ranks > 1:
        raise CaseError(f"{where}: [particles] engine = \"liggghts\" runs on one MPI rank "
                        f"(LIGGGHTS is built on OpenMPI, the coupler's MPI is MPICH), not "
                        f"{n_ranks}: run it serially or use engine = \"lammps\"")
    if case.get("coupling", {}).get("member_threads", 1) > 1:
        raise CaseError(f"{where}: [particles] engine = \"liggghts\" needs [coupling] "
                        f"member_threads = 1 (LIGGGHTS instances are not run in concurrent "
                        f"threads)")


def _check_fluid_present(case: Case, n_ranks: int) -> None:
    """`[coupling]` needs a `[fluid]` table unless `flow` names a frozen analytic flow."""
    if case["coupling"]["flow"] == "turbulence" and "fluid" not in case:
        raise CaseError(f"{case.path or 'case'}: [coupling] flow = 'turbulence' needs a "
                        f"[fluid] table")


def _check_fluid_checkpoint(case: Case, n_ranks: int) -> None:
    """`[coupling] fluid_checkpoint` names a readable file (relative to the working
    directory), checked before anything runs."""
    path = case["coupling"]["fluid_checkpoint"]
    if path is not None and not os.path.isfile(path):
        raise CaseError(f"{case.path or 'case'}: [coupling] fluid_checkpoint = {path!r}: "
                        f"{'is a directory' if os.path.isdir(path) else 'no such file'}")


register_section("particles", Section(
    doc="Primary particles and their interactions (pair_style floc, docs/pair_floc.md; "
        "paper eqs. particle motion/rotation, F_coh). Placed at random at rest, no two "
        "surfaces closer than `min_gap`.",
    keys={
        "N": Key(int, constants.N_PARTICLES, "-", "number of particles (paper: 10,000)", low=1),
        "D_p": Key(float, constants.D_P, "L0", "particle diameter (paper: 0.008)", low=0.0,
                   high=0.25, low_inclusive=False),
        "rho_s": Key(float, REQUIRED, "rho_f", "density ratio rho_p/rho_f", low=0.0,
                     low_inclusive=False),
        "Co": Key(float, REQUIRED, "rho_f U0^2 L0^2", "cohesive number: maximum cohesive "
                                                       "force (eq. Co_definition)", low=0.0),
        "seed": Key(int, 1, "-", "seed of the random placement", low=0),
        "min_gap": Key(float, None, "D_p", "smallest initial surface gap (default: hco)",
                       low=0.0),
        "edry": Key(float, constants.E_DRY, "-", "dry restitution coefficient", low=0.0, high=1.0,
                    low_inclusive=False),
        "friction": Key(float, constants.FRICTION, "-", "Coulomb friction coefficient", low=0.0),
        "zmin": Key(float, constants.ZETA_MIN, "D_p", "roughness zeta_min", low=0.0, low_inclusive=False),
        "hco": Key(float, constants.H_CO, "D_p", "cohesion range h_co", low=0.0, low_inclusive=False),
        "hlub": Key(float, constants.H_LUB, "D_p", "lubrication range h_lub", low=0.0, low_inclusive=False),
        "lubrication": Key(str, "stable", "-", "lubrication integration (docs/pair_floc.md)",
                           choices=("stable", "explicit", "off")),
        "lubtangential": Key(bool, True, "-", "tangential (logarithmic) lubrication"),
        "contact": Key(str, "rigid", "-", "contact calibration: rigid (Biegert et al.'s "
                                           "adaptive model with a stiffness floor that bounds "
                                           "the overlap) or paper (the adaptive model alone; "
                                           "overlaps of tens of % of D_p under sustained "
                                           "loads), docs/pair_floc.md",
                       choices=("rigid", "paper")),
        "overlap": Key(float, constants.OVERLAP, "D_p", "largest overlap of rigid contacts under the "
                                           "reference load and at the impact speed",
                       low=0.0, high=0.5, low_inclusive=False, high_inclusive=False),
        "contact_load": Key(float, None, "rho_f U0^2 L0^2", "reference load of rigid "
                                                             "contacts (default: Co + the "
                                                             "strain-rate drag on a doublet, "
                                                             "3 pi mu D_p G D_p / 2)",
                            low=0.0),
        "pair": Key(str, "floc", "-", "particle interactions: floc (pair_style floc, the "
                                      "paper's) or stock (LIGGGHTS' hertz + tangential "
                                      "history + sjkr cohesion matched to the rigid "
                                      "contacts, no lubrication; engine liggghts, drag "
                                      "explicit; docs/liggghts.md)",
                    choices=("floc", "stock")),
        "engine": Key(str, "lammps", "-", "particle engine: lammps (the PyPI wheel) or "
                                          "liggghts (LIGGGHTS 3.8 with pair floc, one rank; "
                                          "docs/liggghts.md)",
                      choices=("lammps", "liggghts")),
    },
    checks=[_check_gaps, _check_engine]))

register_section("coupling", Section(
    doc="The one-way coupled run (paper section 2): per fluid step dt, n_sub LAMMPS "
        "steps dt_p = dt/n_sub with Stokes drag from the fluid velocity sampled at the "
        "particles.",
    keys={
        "flow": Key(str, "turbulence", "-", "carrier flow: the spectral solver of [fluid], "
                                             "or a frozen analytic flow (no solver)",
                    choices=("turbulence", "uniform", "taylor_green", "cellular")),
        "flow_amplitude": Key(float, 0.05, "U0", "velocity amplitude of a frozen flow",
                              low=0.0),
        "flow_grid": Key(int, 32, "nodes per edge", "grid on which a frozen flow is "
                                                     "sampled", low=4, high=1024),
        "flow_dt": Key(float, 0.05, "T0", "fluid step of a frozen flow", low=0.0,
                       low_inclusive=False),
        "flow_Re": Key(float, 5000.0, "-", "Reynolds number (viscosity 1/Re of the drag) "
                                           "of a frozen flow", low=0.0, low_inclusive=False),
        "flow_period": Key(float, 0.0, "T0", "period P of a time-harmonic frozen flow, "
                                             "u(x) cos(2 pi t / P); 0: steady", low=0.0),
        "spinup": Key(float, 0.0, "T0", "fluid-only time before the particles are inserted "
                                        "(ignored with fluid_checkpoint)", low=0.0),
        "fluid_checkpoint": Key(str, None, "-", "start the fluid from this checkpoint of "
                                                "`coupler turbulence` (stationary field; "
                                                "another grid's is regridded spectrally)"),
        "duration": Key(float, REQUIRED, "T0", "particle-phase duration (time after "
                                                "insertion)", low=0.0, low_inclusive=False),
        "n_sub": Key(int, None, "-", "particle substeps per fluid step (default: the "
                                     "smallest >= 15, the paper's, that resolves the "
                                     "shortest expected collision by 10 steps)", low=1),
        "T_c": Key(float, None, "T0", "longest contact duration (default: 10 x the fluid "
                                      "step at insertion, as in the paper)", low=0.0,
                   low_inclusive=False),
        "sampling": Key(str, "auto", "-", "fluid velocity at a particle: volume average "
                                           "(needs D_p >= h), trilinear, nearest; auto = "
                                           "volume where D_p >= h, else trilinear",
                        choices=("auto", "volume", "trilinear", "nearest")),
        "time_interpolation": Key(str, "linear", "-", "fluid velocity over a fluid step: "
                                                      "linear along the particle's path from "
                                                      "its start to its end value, or held "
                                                      "at the end value at the start position "
                                                      "(cheaper, first order)",
                                  choices=("held", "linear")),
        "drag": Key(str, "exact", "-", "drag integration: exact exponential relaxation per "
                                       "substep with every other force (pair floc's "
                                       "implicit step), or explicit (forward Euler, unstable "
                                       "for dt_p > 2 tau_p)", choices=("exact", "explicit")),
        "dump_every": Key(float, 1.0, "T0", "particle dump interval (0: none)", low=0.0),
        "stats_every": STATS_EVERY,
        "snapshot_every": Key(float, 0.0, "T0", "fluid velocity snapshot (HDF5 + XDMF) "
                                                "interval (0: only at the end)", low=0.0),
        "checkpoint_every": Key(float, 20.0, "T0", "checkpoint interval (0: end only)",
                                low=0.0),
        "progress_every": Key(int, 50, "fluid steps", "progress line interval", low=1),
        "threads": THREADS,
        "member_threads": Key(int, 1, "-", "threads that run an ensemble's members' LAMMPS "
                                           "steps concurrently (1: one after the other); "
                                           "the results do not depend on it", low=1),
        "fluid_ahead": Key(bool, False, "-", "the fluid computes its next step in a thread "
                                             "of its own while the particles take theirs "
                                             "(one-way coupling); the results do not "
                                             "depend on it"),
    },
    checks=[_check_fluid_present, _check_fluid_checkpoint]))


# ---- ensembles: several particle systems in one fluid -----------------------------------
def member_cases(case: Case) -> list[tuple[str, Case]]:
    """``(name, case)`` of every member of ``case``'s ``[ensemble]``: the case without the
    ensemble table, with the member's ``[particles]`` keys and its ``coupling = {...}``
    keys of :data:`MEMBER_COUPLING_KEYS`, validated as a case of its own (so each member
    can also be run alone)."""
    from .schema import validate
    out, seen = [], set()
    where = case.path or "case"
    for k, member in enumerate(case["ensemble"]["members"]):
        if not isinstance(member, dict):
            raise CaseError(f"{where}: [ensemble] members[{k}] must be an inline table "
                            f"{{name = ..., <[particles] keys>}}")
        name = member.get("name")
        if not isinstance(name, str) or not name or "/" in name or name.startswith("."):
            raise CaseError(f"{where}: [ensemble] members[{k}]: needs a name (a string usable "
                            f"as a folder name), got {name!r}")
        if name in seen:
            raise CaseError(f"{where}: [ensemble] members: the name {name!r} appears twice")
        seen.add(name)
        data = {t: {k: x for k, x in v.items() if x is not None}      # unset keys stay unset
                for t, v in case.items() if t != "ensemble"}
        data["particles"].update({key: v for key, v in member.items()
                                  if key not in ("name", "coupling")})
        data["coupling"].update(member.get("coupling", {}))
        member_case = validate(data, source=f"{where} [ensemble] member {name!r}")
        member_case.path = case.path
        out.append((name, member_case))
    return out


def _check_ensemble(case: Case, n_ranks: int) -> None:
    """`[ensemble] members` are inline tables with a unique `name` and `[particles]` keys
    only (the fluid and the coupling are shared), each valid as a case of its own."""
    where = case.path or "case"
    if not case["ensemble"]["members"]:
        raise CaseError(f"{where}: [ensemble] members is empty")
    for k, member in enumerate(case["ensemble"]["members"]):
        if isinstance(member, dict):
            other = [key for key in member if key not in ("name", "coupling") and key not in
                     SCHEMA_PARTICLE_KEYS]
            coupling = member.get("coupling", {})
            if not isinstance(coupling, dict):
                raise CaseError(f"{where}: [ensemble] members[{k}]: coupling must be an "
                                f"inline table of {', '.join(MEMBER_COUPLING_KEYS)}")
            other += [f"coupling.{key}" for key in coupling if key not in MEMBER_COUPLING_KEYS]
            if other:
                raise CaseError(f"{where}: [ensemble] members[{k}]: {', '.join(other)}: members "
                                f"may change [particles] keys (known: "
                                f"{', '.join(SCHEMA_PARTICLE_KEYS)}) and, in coupling = "
                                f"{{...}}, {', '.join(MEMBER_COUPLING_KEYS)}; the fluid and "
                                f"the rest of the coupling are shared")
    member_cases(case)


SCHEMA_PARTICLE_KEYS = tuple(SCHEMA["particles"].keys)
#: [coupling] keys that act on the particles' side only, which a member may change.
MEMBER_COUPLING_KEYS = ("sampling", "time_interpolation", "drag", "n_sub", "T_c")

register_section("ensemble", Section(
    doc="Several particle systems (members) in one fluid, advanced together: the fluid is "
        "solved once for all (docs/coupled_runs.md, \"Ensembles\"). Each member is the case's "
        "`[particles]` with its own overrides, e.g. `members = [{name = \"seed1\", seed = 1}, "
        "{name = \"seed2\", seed = 2}]`, and optionally the particle-side coupling keys "
        "`coupling = {time_interpolation = \"held\"}` (sampling, time_interpolation, drag, "
        "n_sub, T_c); its outputs go to `RUN/members/<name>/` as if it had been run alone.",
    keys={
        "members": Key(list, REQUIRED, "-", "inline tables {name = ..., <[particles] keys>}"),
    },
    checks=[_check_ensemble]))
