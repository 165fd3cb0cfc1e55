"""Mutation check: deliberate wrong-physics edits that the test suite must catch.

Each mutation below is one small edit (a flipped sign, a factor, a dropped term) of the
physics code. For each, this script copies the checkout (tracked files) into a scratch
directory, applies the edit there, rebuilds the LAMMPS plugin when the edit is in
``custom_pairstyle/`` (the scratch build is loaded through ``FLOC_PLUGIN_DIR``), and runs
the tests named for it. A mutation is *killed* when those tests fail; the report lists the
kill rate, and the script exits non-zero unless every mutation is killed. Before the
mutations, the same tests run on the unmodified copy and must pass, so a kill is never an
artefact of a broken set-up.

    python tests/mutations.py               # all mutations (~15 min on 2 cores)
    python tests/mutations.py --list        # names, edits and killing tests
    python tests/mutations.py squeeze_x2    # only the named ones

Run it with the interpreter of an environment where the project is installed
(``.venv/bin/python tests/mutations.py``); it needs ``cmake`` (installed with the
project's build requirements) for the plugin mutations. The file is not collected by
pytest (its name does not start with ``test_``).
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@dataclass(frozen=True)
class Mutation:
    name: str
    why: str                       # the physics it breaks
    path: str                      # file, relative to the repository root
    old: str                       # exact text; must occur `count` times
    new: str
    tests: tuple[str, ...]         # pytest node ids that must fail
    count: int = 1
    needs_liggghts: bool = False   # its tests need the LIGGGHTS engine (else it is skipped)

    @property
    def needs_build(self) -> bool:
        return self.path.startswith("custom_pairstyle/")


SUSTAINED = "tests/particles/test_pair_floc_sustained.py"
ALIGN = "tests/analysis/test_analysis_stages_alignment.py"

MUTATIONS = (
    Mutation("alignment_du_sign", "velocity difference du = u_f,j - u_f,c: extension and "
             "compression swap", "coupler/analysis/alignment.py",
             "du = ufc_all[sel] - u_f[j]", "du = u_f[j] - ufc_all[sel]", (ALIGN,)),
    Mutation("alignment_strain_sign", "S = -sym(A): eigenvalue order reversed",
             "coupler/analysis/alignment.py",
             "S = 0.5 * (A + np.swapaxes(A, 1, 2))", "S = -0.5 * (A + np.swapaxes(A, 1, 2))",
             (ALIGN,)),
    Mutation("squeeze_x2", "squeeze resistance 12 pi mu R_eff^2 / zeta (Cox 1974 has 6 pi)",
             "custom_pairstyle/floc_forces.h",
             "return 6.0 * PI * mu * r_eff * r_eff / gap;",
             "return 12.0 * PI * mu * r_eff * r_eff / gap;",
             ("tests/particles/test_pair_floc_wet.py::test_wet_restitution_matches_the_lubrication_impulse",
              f"{SUSTAINED}::test_pulled_chains_open_at_the_resolved_rate")),
    Mutation("contact_damping_plus_15pct", "normal dashpot 15% too strong (Biegert et al. eq. 18)",
             "custom_pairstyle/floc_forces.h",
             "return 2.0 * fit.lambda * m_eff / (fit.tstar_per_tc * t_c);",
             "return 2.3 * fit.lambda * m_eff / (fit.tstar_per_tc * t_c);",
             ("tests/particles/test_pair_floc_contact.py::test_head_on_restitution_and_duration",)),
    Mutation("stokes_drag_plus_5pct", "Stokes drag 3.15 pi mu D instead of 3 pi mu D",
             "custom_pairstyle/floc_forces.h",
             "return 3.0 * PI * mu * diameter;", "return 3.15 * PI * mu * diameter;",
             (f"{SUSTAINED}::test_stokes_drag_terminal_velocity_under_a_sustained_force",)),
    Mutation("lubrication_without_sustained_force",
             "the implicit lubrication update ignores the other forces (damps v only): a "
             "pulled pair drifts at F dt/(m c) instead of F/gamma",
             "custom_pairstyle/fix_floc_resistance.cpp",
             "v[i][c] + f[i][c]) * df", "v[i][c]) * df",
             (f"{SUSTAINED}::test_pulled_chains_open_at_the_resolved_rate",), count=2),
    Mutation("forcing_variance_without_T_L", "forcing variance D_s/Re^3 (no 1/T_L)",
             "coupler/fluid/forcing.py",
             "self.sigma2 = d_s / (t_l * re ** 3)", "self.sigma2 = d_s / re ** 3",
             ("tests/fluid/test_fluid_solver.py::test_forcing_variance_and_correlation_time_scale_with_t_l",)),
    Mutation("forcing_correlation_without_T_L", "OU factor exp(-dt) instead of exp(-dt/T_L)",
             "coupler/fluid/forcing.py",
             "a = np.exp(-dt / self.t_l)", "a = np.exp(-dt)",
             ("tests/fluid/test_fluid_solver.py::test_forcing_variance_and_correlation_time_scale_with_t_l",)),
    Mutation("time_interpolation_reversed", "linear u_f over a fluid step runs from the "
             "end-of-step value back to the start one", "coupler/particles/drag_system.py",
             "self.gamma * (uf - (1.0 - s) * du)", "self.gamma * (uf - s * du)",
             ("tests/coupling/test_coupled_run.py::test_stokes_particles_in_an_oscillating_uniform_flow",)),
    Mutation("time_interpolation_without_path", "linear u_f ends at the start position "
             "instead of following the particle", "coupler/runs/coupled.py",
             "sampler.prepare(x + dt * self.particles.local_velocities() if linear else x, d)",
             "sampler.prepare(x, d)",
             ("tests/coupling/test_coupled_turbulence_physics.py::"
              "test_small_stokes_number_particles_lag_by_tau_p_du_dt",)),
    Mutation("fluid_ahead_past_checkpoints", "the fluid runs ahead also where a checkpoint "
             "must save it at the particles' time: a resume from there starts the fluid a "
             "step late", "coupler/runs/stepping.py",
             "return not any(reached(t_next, out.next) for out in self.fluid_outputs)",
             "return True",
             ("tests/coupling/test_run_directory.py::"
              "test_the_fluid_ahead_of_the_particles_changes_no_bit",)),
    Mutation("claims_loose_tolerance", "an 'about x' of the paper counted as reproduced "
             "within 75% instead of 25%", "coupler/reproduction/rules.py",
             "RELATIVE_TOL, PARTLY_TOL = 0.25, 0.5", "RELATIVE_TOL, PARTLY_TOL = 0.75, 0.5",
             ("tests/analysis/test_reproduction.py::"
              "test_about_x_is_reproduced_within_a_quarter_or_two_seed_spreads",)),
    Mutation("liggghts_timestep_left_to_the_command", "on LIGGGHTS the particle step is "
             "changed by its own timestep command, which a run without setup never hands to "
             "fix nve/sphere: the particles keep the first fluid step's dt_p",
             "coupler/particles/engines.py", "        lmp.set_timestep(dt)\n",
             "        lmp.command(f\"timestep {dt:.17g}\")\n",
             ("tests/coupling/test_liggghts_coupled.py::"
              "test_the_same_run_on_both_engines_also_when_resumed",), needs_liggghts=True),
    Mutation("n_f_lar_over_two_particles", "n_f,lar averaged over N_p >= 2 instead of >= 3",
             "coupler/analysis/statistics.py", "lar = n_p >= 3", "lar = n_p >= 2",
             ("tests/analysis/test_analysis_flocs.py::test_frame_summary_of_a_known_frame",)),
    Mutation("growth_crossing_anywhere", "growth-rate curves that cross ten times later than "
             "the paper's t = 5 still counted as reproducing its crossover",
             "coupler/reproduction/rules.py",
             "near = all(0.5 * t_paper <= x <= 2.0 * t_paper for x in cross)",
             "near = all(0.05 * t_paper <= x <= 20.0 * t_paper for x in cross)",
             ("tests/analysis/test_reproduction_rules.py::"
              "test_growth_rates_that_cross_after_the_early_stage",)),
    Mutation("stale_plateau_verdict_reused", "a cached analysis with an older rule's plateau "
             "verdict copied into the results instead of being made again",
             "coupler/reproduction/collect.py",
             "    if not _same(cached, stage_of_frames(os.path.join(analysis_dir, \"frames.csv\")), "
             "STAGE_KEYS):\n        return True\n", "",
             ("tests/analysis/test_reproduction.py::test_collect_a_coupled_run_and_report_it",)),
    Mutation("campaigns_ignore_each_others_locks", "a campaign that finds a run locked by "
             "another one makes it too (two processes writing one run directory)",
             "coupler/reproduction/campaign.py",
             "fcntl.flock(fh, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))",
             "fcntl.flock(fh, fcntl.LOCK_SH | (0 if wait else fcntl.LOCK_NB))",
             ("tests/analysis/test_reproduction.py::"
              "test_a_campaign_passes_over_the_run_another_campaign_holds",)),
    Mutation("plateau_of_a_run_under_way", "the plateau of a run collected part-way counted "
             "as its equilibrium, though the run's continuation moves the plateau test's last "
             "third", "coupler/reproduction/results.py",
             'return bool(self.summary["stage"].get("reached")) and bool(\n'
             '            self.summary.get("finished", True))',
             'return bool(self.summary["stage"].get("reached"))',
             ("tests/analysis/test_reproduction.py::"
              "test_a_plateau_value_is_judged_only_at_equilibrium",)),
    Mutation("ladder_rungs_over_their_own_windows", "rungs at equilibrium averaged over "
             "windows that start at their own onsets: a statistic still drifting in the "
             "equilibrium stage differs by the windows' start, not by the rung",
             "coupler/reproduction/ladder.py",
             "window = (onset, short.t_end) if onset < short.t_end else None",
             "window = None",
             ("tests/analysis/test_reproduction.py::"
              "test_rungs_at_equilibrium_are_compared_over_their_common_times",)),
    Mutation("serial_command_on_every_rank", "a serial command started under mpirun runs on "
             "every rank: two writers of one results folder and its analysis's HDF5 file",
             "coupler/commands/__init__.py",
             "            if comm.rank == 0:\n                with serial_section():\n"
             "                    status = action(args)",
             "            with serial_section():\n                status = action(args)",
             ("tests/analysis/test_reproduction.py::"
              "test_results_commands_under_mpirun_work_on_rank_0_alone",)),
    Mutation("one_seed_trend_without_spread", "a sweep case of one realisation taken as "
             "having no seed spread: a trend between single seeds counts as resolved "
             "however small the difference", "coupler/reproduction/rules.py",
             "return s.sd if s.n > 1 else relative_sd * abs(s.mean)", "return s.sd",
             ("tests/analysis/test_reproduction.py::"
              "test_a_case_of_one_seed_is_given_the_pooled_seed_spread",)),
    Mutation("mean_error_of_independent_samples", "the error of a window mean taken as "
             "that of independent samples: a slow wander of theta_ad - theta_br passes "
             "for a significant difference", "coupler/fluid/averaging.py",
             "min(1.0, 2.0 * tau / span)", "1.0 / ts.size",
             ("tests/analysis/test_reproduction.py::"
              "test_theta_ad_against_theta_br_counts_the_correlation_of_the_intervals",)),
    Mutation("part_way_over_a_further_collection", "a campaign stopped before a run's end "
             "collects it part-way also where its results went further (an earlier start "
             "on a lost machine): the statistics of a longer run are replaced by a shorter "
             "one's", "coupler/reproduction/campaign.py",
             "    if collected is None or collected < (t or 0.0) - 1e-9:\n"
             "        _collect(p, out,",
             "    if True:\n        _collect(p, out,",
             ("tests/analysis/test_reproduction.py::"
              "test_a_campaign_stopped_before_a_runs_end_collects_it_part_way",)),
    Mutation("nested_serial_command_broadcasts", "a serial command that rank 0 calls on its "
             "own (the analysis of a campaign's collection) broadcasts its status as if every "
             "rank had called it: the other ranks take it for their next collective and go "
             "out of step at the next run", "coupler/commands/__init__.py",
             "if comm.size == 1 or _serial_depth:", "if comm.size == 1:",
             ("tests/analysis/test_reproduction.py::"
              "test_a_campaign_under_mpirun_makes_its_runs_one_after_the_other_in_step",)),
    Mutation("status_guide_on_another_grid", "`campaign --status` paces the first seed of a "
             "case by the furthest run of any grid: early on, where the fluid's share of the "
             "cost differs between grids, the scale it takes does not hold later",
             "coupler/reproduction/campaign.py",
             "g.grid == own.grid,", "True,",
             ("tests/analysis/test_reproduction.py::"
              "test_the_campaign_status_estimates_the_wall_time_left_from_the_series_pace",)),
    Mutation("status_restart_without_its_record", "`campaign --status` forgets, for a run "
             "collected part-way whose directory is gone, the hours its own record took to "
             "where it got: the run is made afresh, and its estimate is short by them",
             "coupler/reproduction/campaign.py",
             "+ (own.at(t) if again else 0.0))", ")",
             ("tests/analysis/test_reproduction.py::"
              "test_a_run_collected_part_way_elsewhere_is_estimated_from_its_own_record",)),
    Mutation("k2_of_a_run_without_flocs", "k_2 and the section-5 models "
             "are fitted to a run whose mean D_f never leaves D_p (Flo1: n_f = 1 for flocs "
             "of one or two particles): its undetermined k_2 of about 0 enters the k_2 law's "
             "refit and eq:fitting_nf counts it as a miss",
             "coupler/reproduction/model_rules.py",
             "if not largest > FLOCCED:", "if False:",
             ("tests/analysis/test_reproduction_rules.py::"
              "test_a_case_with_hardly_any_flocs_has_no_k2_and_no_n_f_to_match",)),
    Mutation("plan_cfl_speed_4_u_rms", "`coupler plan` takes the solver's CFL speed "
             "max(|u|+|v|+|w|) as 4 u_rms: its fluid step is 1.5-1.75 times the one the run "
             "takes, so its substeps, stiffness numbers and costs are those of another run",
             "coupler/coupling/planner.py",
             "CFL_SPEED_PER_U_RMS = 7.0", "CFL_SPEED_PER_U_RMS = 4.0",
             ("tests/coupling/test_coupled_plan.py::"
              "test_fluid_step_estimate_is_the_step_the_solver_takes",)),
    Mutation("stretching_over_single_particles", "the paper's reading of theta_id,gro >> "
             "theta_id,shr (flocs stretched until they break) judged over all flocs, whose "
             "single particles that stay single count as growing",
             "coupler/reproduction/rules.py",
             's = spread([gro_shr_ratio(r, "_np2") for r in have], have)',
             's = spread([gro_shr_ratio(r) for r in have], have)',
             ("tests/analysis/test_reproduction.py::"
              "test_stretching_is_judged_on_the_flocs_that_can_change_shape",)),
    Mutation("psd_shape_without_peak", "the equilibrium size distribution's shape judged on "
             "its exponential decay alone: a distribution that peaks above the smallest bin "
             "passes for the paper's", "coupler/reproduction/rules.py",
             "good += sum(peak and r2 >= 0.9 for _, r2, peak in rates)",
             "good += sum(r2 >= 0.9 for _, r2, peak in rates)",
             ("tests/analysis/test_reproduction.py::"
              "test_the_size_distribution_shape_needs_its_peak_in_the_smallest_bin",)),
    Mutation("ladder_bound_without_seed_spread", "a rung's error bound taken as its "
             "difference alone: `coupler plan --tolerance` proposes a rung whose seeds admit "
             "a larger error than the tolerance", "coupler/reproduction/ladder.py",
             "abs(self.difference(s)) + self.allowed(s) for s", "abs(self.difference(s)) for s",
             ("tests/analysis/test_reproduction.py::"
              "test_plan_takes_the_cheapest_judged_rung_whose_bound_meets_the_tolerance",)),
)


def copy_checkout(dest: str) -> None:
    """Copy the tracked files of the checkout (with uncommitted edits) into ``dest``."""
    files = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, check=True,
                           capture_output=True).stdout.decode().split("\0")
    for rel in filter(None, files):
        src = os.path.join(REPO, rel)
        if not os.path.isfile(src):
            continue
        os.makedirs(os.path.dirname(os.path.join(dest, rel)), exist_ok=True)
        shutil.copy2(src, os.path.join(dest, rel))


def apply(m: Mutation, root: str) -> None:
    path = os.path.join(root, m.path)
    with open(path) as fh:
        text = fh.read()
    found = text.count(m.old)
    if found != m.count:
        raise SystemExit(f"mutation {m.name}: {m.path} holds {found} copies of {m.old!r}, "
                         f"expected {m.count}; update tests/mutations.py to the code")
    with open(path, "w") as fh:
        fh.write(text.replace(m.old, m.new))


def build_plugin(root: str, log) -> str:
    """Configure and compile the plugin of the scratch copy; returns the build directory."""
    build = os.path.join(root, "_build")
    cmake = shutil.which("cmake", path=os.path.dirname(sys.executable)) or shutil.which("cmake")
    if not cmake:
        raise SystemExit("cmake not found (pip install cmake, or install the project's "
                         "build requirements)")
    for cmd in ([cmake, "-S", os.path.join(root, "custom_pairstyle"), "-B", build,
                 f"-DPython_EXECUTABLE={sys.executable}"],
                [cmake, "--build", build, "-j", str(os.cpu_count() or 1)]):
        subprocess.run(cmd, check=True, stdout=log, stderr=subprocess.STDOUT)
    return build


def run_tests(root: str, tests: tuple[str, ...], plugin_dir: str | None, log) -> int:
    env = dict(os.environ, PYTHONPATH=root, OMP_NUM_THREADS="1")
    env.pop("FLOC_PLUGIN_DIR", None)
    if plugin_dir:
        env["FLOC_PLUGIN_DIR"] = plugin_dir
    proc = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                           *tests], cwd=root, env=env, stdout=log, stderr=subprocess.STDOUT)
    return proc.returncode


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("names", nargs="*", help="mutations to run (default: all)")
    ap.add_argument("--list", action="store_true", help="print the mutations and exit")
    ap.add_argument("--keep", action="store_true", help="keep the scratch directories")
    args = ap.parse_args()
    known = {m.name: m for m in MUTATIONS}
    unknown = [n for n in args.names if n not in known]
    if unknown:
        raise SystemExit(f"unknown mutation(s) {unknown}; known: {sorted(known)}")
    chosen = [known[n] for n in args.names] if args.names else list(MUTATIONS)
    if any(m.needs_liggghts for m in chosen):
        sys.path.insert(0, REPO)              # this checkout's coupler, as the tests use
        from coupler.particles import liggghts_instance
        reason = liggghts_instance.available()
        if reason:
            print(f"skipping the mutations that need LIGGGHTS: {reason}")
            chosen = [m for m in chosen if not m.needs_liggghts]
    if args.list:
        for m in chosen:
            print(f"{m.name}: {m.why}\n    {m.path}: {m.old!r} -> {m.new!r}\n    must fail: "
                  + " ".join(m.tests))
        return 0

    scratch = tempfile.mkdtemp(prefix="floc-mutations-")
    print(f"scratch directory {scratch} (logs per mutation there)")
    base = os.path.join(scratch, "baseline")
    copy_checkout(base)
    tests = tuple(dict.fromkeys(t for m in chosen for t in m.tests))
    with open(os.path.join(scratch, "baseline.log"), "w") as log:
        plugin = build_plugin(base, log) if any(m.needs_build for m in chosen) else None
        rc = run_tests(base, tests, plugin, log)
    if rc != 0:
        print(f"the unmodified checkout fails its tests (pytest rc {rc}); see "
              f"{scratch}/baseline.log")
        return 2
    print(f"baseline: the {len(tests)} killing test sets pass on the unmodified checkout")

    killed = []
    for m in chosen:
        root = os.path.join(scratch, m.name)
        copy_checkout(root)
        apply(m, root)
        t0 = time.perf_counter()
        with open(os.path.join(scratch, f"{m.name}.log"), "w") as log:
            plugin = build_plugin(root, log) if m.needs_build else None
            rc = run_tests(root, m.tests, plugin, log)
        # pytest: 1 = tests failed (killed); 0 = survived; anything else = set-up error
        status = {0: "SURVIVED", 1: "killed"}.get(rc, f"ERROR (pytest rc {rc})")
        if rc == 1:
            killed.append(m.name)
        print(f"  {m.name:38s} {status:9s} {time.perf_counter() - t0:6.0f} s   {m.why}")
        if not args.keep:
            shutil.rmtree(root, ignore_errors=True)
    print(f"kill rate {len(killed)}/{len(chosen)}")
    if not args.keep:
        shutil.rmtree(base, ignore_errors=True)
    return 0 if len(killed) == len(chosen) else 1


if __name__ == "__main__":
    sys.exit(main())
