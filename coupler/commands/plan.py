"""``coupler plan CASE.toml``: stability numbers, cost and the cheapest adequate fidelity."""
from __future__ import annotations

import contextlib
import os


def register(sub) -> None:
    p = sub.add_parser(
        "plan", help="without running: stability numbers, estimated cost, cheapest fidelity",
        description="Estimate the fluid step a coupled case will run with, print its "
                    "stability numbers (the checks of `coupler run`), measure this "
                    "machine's cost per unit simulated time with a short calibration, and "
                    "for --tolerance pick the cheapest configuration of the fidelity "
                    "ladder (docs/fidelity.md) whose measured errors meet it. Exit code 2 "
                    "if the case would be refused.")
    p.add_argument("case")
    p.add_argument("--tolerance", type=float, default=None,
                   help="largest relative error accepted against the most faithful rung: in "
                        "N_f, mean D_f and n_f,lar early on (the shipped ladder of "
                        "benchmarks/fidelity.py), and at equilibrium in these and theta_big, "
                        "seed spread included (the ladder of the results folder)")
    p.add_argument("--results", default="results", metavar="DIR",
                   help="the campaign's results folder whose equilibrium ladder --tolerance "
                        "reads (default: results)")
    p.add_argument("--no-calibrate", action="store_true",
                   help="skip the timing calibration (seconds to a minute at 128^3)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Under mpirun every rank calibrates (the fluid and LAMMPS on all of them, as the run
    will be), and rank 0 alone prints."""
    from mpi4py import MPI
    if MPI.COMM_WORLD.rank == 0:
        return _plan(args, MPI.COMM_WORLD.size)
    with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):
        return _plan(args, MPI.COMM_WORLD.size)


def _plan(args, ranks: int) -> int:
    from ..config import CaseError, load_case
    from ..coupling import planner, preflight

    try:
        case = load_case(args.case, require=("particles", "coupling"))
        preflight.initial_positions(case)
    except CaseError as exc:
        print(f"coupler plan: {exc}")
        return 2
    est = planner.fluid_estimate(case)
    c, p = case["coupling"], case["particles"]
    print(f"case {case.label()}: fluid estimate from {est['source']}")
    if est["eta"] is not None:
        print(f"  u_rms = {est['u_rms']:.4g}, eta = {est['eta']:.4g}, epsilon = {est['epsilon']:.4g}")
    plan_c = preflight.plan_contacts(case, est["dt"], est["re"],
                                     preflight.shear_rate(est["re"], est["eta"]), est["eta"])
    print(f"  fluid step dt = {est['dt']:.4g}, n_sub = {plan_c.n_sub}"
          f"{'' if c['n_sub'] else ' (automatic)'}, particle step dt_p = "
          f"{est['dt'] / plan_c.n_sub:.4g}")
    nums = planner.stability(case, est)
    print(preflight.report(nums))
    disk = planner.disk_estimate(case)
    size = planner.byte_size
    print(f"  disk: dumps {size(disk['dumps'])} ({disk['frames']} frames), snapshots "
          f"{size(disk['snapshots'])}, checkpoints {size(disk['checkpoints'])} (two kept): "
          f"about {size(disk['total'])}"
          + (f" for {disk['members']} ensemble members" if disk["members"] > 1 else ""))
    refused = _refusal(nums)
    if refused:
        print(f"coupler run would refuse this case: {refused}")
    if "ensemble" in case:
        refused = _check_members(case, est) or refused
    if not args.no_calibrate:
        grid = est["grid"]
        grids = sorted({grid, 32, 64} if case.get("fluid") else {grid})
        print(f"calibrating this machine (grids {grids}, {p['N']} particles) ...", flush=True)
        costs = planner.calibrate_case(case, est, grids, dt_p=est["dt"] / plan_c.n_sub)
        method = c["sampling"] if c["sampling"] != "auto" else (
            "volume" if p["D_p"] * grid >= 1 else "trilinear")
        members = len(case["ensemble"]["members"]) if "ensemble" in case else 1
        cpt, cpt_flocs = (planner.cost_per_time(costs, grid, method, plan_c.n_sub, est["dt"],
                                                members, particles)
                          for particles in ("lammps_step", "lammps_step_flocs"))
        print(f"  fluid step {costs['fluid'][grid] * 1e3:.1f} ms, sampling "
              f"{costs['sampling'].get((grid, method), 0.0) * 1e3:.1f} ms, LAMMPS step "
              f"{costs['lammps_step'] * 1e3:.2f} ms dilute, "
              f"{costs['lammps_step_flocs'] * 1e3:.2f} ms in flocs of "
              f"{planner.FLOC_CALIBRATION_SIZE} ({costs['lubricated_pairs_flocs']} lubricated "
              f"pairs)")
        hours = c["duration"] / 3600
        print(f"  estimated cost: {cpt:.3g} s per unit time dilute, {cpt_flocs:.3g} in flocs: "
              f"{cpt * hours:.3g} to {cpt_flocs * hours:.3g} h for duration "
              f"{c['duration']:g} (+ spin-up), {ranks} rank{'s' if ranks > 1 else ''}"
              + (f", {members} ensemble members in one fluid" if members > 1 else ""))
        print("  (a run starts dilute and slows as its flocs form; one whose flocs stay "
              "small, or that forms few, stays near the first figure: docs/coupled_runs.md, "
              "\"Cost\")")
    print(_measured(args.results, case["case"]["name"], c["duration"]))
    if args.tolerance is not None:
        ladder = planner.read_ladder()
        scene = planner.scene_for(case)
        if not ladder:
            print("no fidelity-ladder measurements shipped (coupler/scenes/fidelity_ladder.csv);"
                  " run benchmarks/fidelity.py")
        else:
            best = planner.cheapest_rung(ladder, scene, args.tolerance)
            if best is None:
                print(f"early stage (t <= 10, one realisation): no measured rung of the {scene} "
                      f"ladder meets tolerance {args.tolerance:g}: use the most faithful "
                      f"configuration")
            else:
                print(f"early stage (t <= 10, one realisation): cheapest rung of the {scene} "
                      f"ladder within {args.tolerance:g}: "
                      f"{best['rung']} ({best['settings']}); measured cost "
                      f"{float(best['cost_ratio']):.2f} x the most faithful, errors N_f "
                      f"{float(best['err_N_f']):.3f}, D_f {float(best['err_D_f']):.3f}, n_f,lar "
                      f"{float(best['err_n_f_lar']):.3f}")
        print(_equilibrium_rung(args.results, scene, args.tolerance))
    return 2 if refused else 0


def _measured(results: str, name: str, duration: float) -> str:
    """The lines on what the collected runs of this case cost (``series`` ``name`` in the
    results folder), for the calibration's estimates to be read against; ``duration``: the
    case's now (T0), which a run finished at a shorter one has yet to reach."""
    from ..reproduction.results import measured_runs

    runs = measured_runs(results, name) if os.path.isdir(results) else []
    if not runs:
        return f"measured ({results}/): no collected run of {name}"
    lines = [f"measured ({results}/): {len(runs)} collected run(s) of {name}, wall time:"]
    for r in runs:
        if not r["finished"]:
            where = f"to t = {r['t_reached']:g} of {r['duration']:g}"
        elif r["duration"] < duration - 1e-9:
            where = (f"to t = {r['t_reached']:g}, its end then (the case now runs to "
                     f"{duration:g})")
        else:
            where = f"to its end t = {r['t_reached']:g}"
        spent = (f"{r['segments']} segment(s)" if r["segments"] is not None
                 else "its last segment only")
        extra = f", {r['members']} members in one fluid" if r["members"] > 1 else ""
        lines.append(f"  {r['run']}: {r['wall_h']:.2f} h {where} ({spent}; "
                     f"{', '.join(r['cpus']) or 'CPU not recorded'}{extra})")
    return "\n".join(lines)


def _equilibrium_rung(results: str, scene: str, tolerance: float) -> str:
    """The line on the cheapest rung of ``scene``'s equilibrium-stage ladder in the results
    folder whose error bound, seed spread included, is within ``tolerance``
    (:func:`coupler.reproduction.ladder.cheapest_within`)."""
    from ..reproduction.ladder import MIN_REALISATIONS, cheapest_within, compare_rungs
    from ..reproduction.results import load_all

    head = f"equilibrium stage ({results}/, docs/reproduction.md):"
    if not os.path.isdir(results):
        return f"{head} no results folder; run from the repository root or give --results"
    rows = compare_rungs(load_all(results)).get(scene)
    if not rows:
        return f"{head} no {scene} rungs to compare"
    ref = rows[0]
    against = f"against {ref.label} ({ref.series}, {len(ref.realisations)} realisations)"
    best = cheapest_within(rows, tolerance)
    if best is None:
        return (f"{head} no {scene} rung judged yet {against}: it takes "
                f"{MIN_REALISATIONS} realisations per rung at equilibrium, in finished runs")
    if best.reference:
        return (f"{head} no cheaper {scene} rung within {tolerance:g} {against}: "
                f"use the reference rung")
    return (f"{head} cheapest {scene} rung within {tolerance:g} {against}: {best.label} "
            f"({best.series}, {len(best.realisations)} realisations, {best.verdict}); "
            f"cost {best.cost_ratio:.2f} x the reference per realisation, error bound "
            f"{100 * best.bound():.1f}%")


def _refusal(nums) -> str:
    """The pre-flight's refusal message for these stability numbers, or "" if none fails."""
    from ..coupling import preflight

    try:
        preflight.check(nums)
    except preflight.PreflightError as exc:
        return str(exc)
    return ""


def _check_members(case, est) -> bool:
    """Print each ensemble member's substeps and pre-flight verdict (a member may set its
    own substeps or contacts), at the case's fluid estimate; True if any would be refused
    (`coupler run` checks each member at insertion)."""
    from ..config.tables import member_cases
    from ..coupling import planner, preflight

    g = preflight.shear_rate(est["re"], est["eta"])
    refused = False
    for name, member in member_cases(case):
        nums = planner.stability(member, est)
        n_sub = preflight.plan_contacts(member, est["dt"], est["re"], g, est["eta"]).n_sub
        why = _refusal(nums)
        steps = {x.name: x.value for x in nums}.get("collision steps")
        print(f"  member {name!r}: n_sub = {n_sub}"
              + (f", collision steps {steps:.3g}" if steps is not None else "")
              + (f": coupler run would refuse it: {why}" if why else ": ok"))
        refused = refused or bool(why)
    return refused


