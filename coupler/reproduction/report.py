"""docs/reproduction.md's tables and figures, regenerated from the results folder alone.

:func:`write_report` evaluates every claim of :mod:`coupler.reproduction.claims`, and
replaces the generated blocks of the document (between ``<!-- BEGIN name -->`` and
``<!-- END name -->``): ``runs`` (what was run, how far, at what cost), ``equilibrium``
(the equilibrium values per case with seed spread), ``constraint`` (section 4.6 for Flo9),
``ladder`` (the fidelity rungs against each other, :mod:`coupler.reproduction.ladder`),
``models`` (section 5), ``claims`` (the claims table) and ``verdicts`` (their count). The
figures go next to the document, into ``reproduction/``: one per sweep with the cases as
lines and their seed spread shaded, the equilibrium size distributions, Flo9 against the
paper, and two per case with several fidelity rungs (against time; cost against accuracy).
"""
from __future__ import annotations

import os
import re
import warnings

import numpy as np

from ..analysis.ensemble_stats import combine, plot_comparison
from ..atomic_files import write_text_atomic
from .claims import evaluate_all
from .collect import ROLES as ROLE_ORDER
from .ladder import LADDER_STATS, compare_rungs
from .results import Realisation, campaign_by_case, load_all, rung_key, spread
from .rules import NOT_JUDGED, PARAM, SWEEPS, VERDICTS

BLOCKS = ("runs", "equilibrium", "constraint", "ladder", "models", "claims", "verdicts")


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def runs_table(realisations: list[Realisation]) -> str:
    """Per run and rung: case, realisations, time reached, plateaus, wall time."""
    runs: dict[tuple, list[Realisation]] = {}
    for r in realisations:
        runs.setdefault((r.summary["run"], rung_key(r)), []).append(r)
    lines = ["| run | role | case | grid, sampling, u_f in time, contacts, substeps | realisations | "
             "t reached / planned (T0) | plateau | wall time (h) | wall to t_eq (h) |"
             " wall per 1000 T0 and realisation (h) | G measured (paper's) | CPU |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (name, _), rs in sorted(runs.items()):
        s = rs[0].summary
        rung = s["rung"]
        t = min(float(r.summary["t_reached"] or r.t_end) for r in rs)
        # summary.json of runs made before the run layer covered only the last segment;
        # the progress lines sum them all
        logged = rs[0].progress["wall_s"][-1] if rs[0].progress else None
        wall = max([w for w in (s.get("wall_s"), logged) if w and np.isfinite(w)],
                   default=None)
        wall_h = f"{wall / 3600:.2f}" if wall else "-"
        members = s.get("members_in_run") or len(rs)     # they share one wall clock
        per = (f"{wall / 3600 / (t / 1000) / members:.2f}" if wall and t > 0 else "-")
        at_eq = [r.wall_at(float(r.summary["stage"]["t_eq"])) for r in rs if r.reached]
        at_eq = f"{max(at_eq) / 3600:.2f}" if at_eq and all(map(np.isfinite, at_eq)) else "-"
        several = sum(key[0] == name for key in runs) > 1   # members at different rungs
        names = (" (" + ", ".join(r.summary["realisation"] for r in rs) + ")") if several else ""
        lines.append(f"| {name}{names} | {rs[0].role} | {s['paper_case']} | {rung['grid']}^3, {rung['sampling']}, "
                     f"{rung['time_interpolation']}, {rung['contact']}, "
                     f"{rung.get('n_sub') or 'automatic'} | {len(rs)} | "
                     f"{t:.0f} / {s['duration']:.0f}{'' if s['finished'] else ' (running)'} | "
                     f"{sum(r.reached for r in rs)} of {len(rs)} | {wall_h} | {at_eq} | {per} | "
                     f"{_measured_g(rs)} ({PARAM[s['paper_case']]['G']:g}) | "
                     f"{'; '.join(s.get('cpus') or ['-'])} |")
    return "\n".join(lines)


def _measured_g(rs: list[Realisation]) -> str:
    """The mean shear rate G = 1/(Re eta^2) of the realisations' flow over the particles'
    time (summary "flow", from fluid_stats.csv), "-" for results collected without it."""
    g = [r.summary["flow"]["G"] for r in rs if r.summary.get("flow")]
    return f"{np.mean(g):.3g}" if g else "-"


def _run_groups(realisations: list[Realisation], keep=lambda r: True,
                by_rung: bool = False) -> list[list[Realisation]]:
    """The realisations that ``keep`` accepts, grouped by series (a run, or a campaign
    entry's runs of one case with several seeds) and fidelity rung, in the
    order campaign, ladder, context, then case number and run name."""
    groups: dict[tuple, list[Realisation]] = {}
    for r in realisations:
        if keep(r):
            key = (ROLE_ORDER.index(r.role), int(r.case[3:]), r.series,
                   rung_key(r) if by_rung else "")
            groups.setdefault(key, []).append(r)
    return [groups[k] for k in sorted(groups)]


def _window_label(rs: list[Realisation], provisional: str = "provisional: ") -> str:
    """"equilibrium" when every realisation has its plateau, else the last-third window."""
    if all(r.reached for r in rs):
        return "equilibrium"
    return (f"{provisional}last third, t = {min(r.window[0] for r in rs):.0f}-"
            f"{min(r.t_end for r in rs):.0f}")


def _signed_percent(fraction: float) -> str:
    return f"{round(100.0 * fraction, 1) + 0.0:+.1f}%"       # + 0.0: no "-0.0%"


def equilibrium_table(realisations: list[Realisation]) -> str:
    """Per case and run: the equilibrium (or provisional, last-third) values, seed mean
    +- sd, and the seeds' mean trend of N_f, D_f and theta_big across the window; the
    campaign's rows first, then the ladder's and the context runs'."""
    cols = [("N_f,eq", lambda r: r.summary["stage"]["N_f_eq"]),
            ("t_eq", lambda r: r.summary["stage"]["t_eq"]),
            ("mean D_f/eta", lambda r: r.frames_mean("D_f_mean") / r.eta),
            ("mean D_f/D_p", lambda r: r.frames_mean("D_f_mean") / r.d_p),
            ("n_f,lar", lambda r: r.frames_mean("n_f_lar_mean")),
            ("theta_big", lambda r: r.frames_mean("theta_big")),
            ("overlap p99 / D_p", lambda r: r.frames_mean("overlap_p99"))]
    drifts = ("N_f", "D_f_mean", "theta_big")
    lines = ["| case | run (role) | window | " + " | ".join(c for c, _ in cols)
             + " | drift per 1000 T0: N_f, mean D_f, theta_big |",
             "|---|---|---|" + "---|" * (len(cols) + 1)]
    for rs in _run_groups(realisations, by_rung=True):
        s = rs[0].summary
        names = [r.label for r in rs]
        who = rs[0].series + (f" ({', '.join(names)})" if rs[0].role != "campaign"
                              and names != ["run"] else "")
        drift = ", ".join(_signed_percent(np.mean([r.frames_drift(c)[0] for r in rs]))
                          for c in drifts)
        lines.append(f"| {s['paper_case']} | {who} ({rs[0].role}) | {_window_label(rs)} | "
                     + " | ".join(str(spread([f(r) for r in rs], rs)) for _, f in cols)
                     + f" | {drift} |")
    return "\n".join(lines)


def constraint_table(realisations: list[Realisation]) -> str:
    """The paper's section-4.6 statistics (Flo9) per run and role, over each run's window,
    with the paper's values in the first row."""
    from .rules import big_growth_mean, big_whole_mean, gro_shr_ratio
    cols = [("mean D_f/eta", "< 1", lambda r: r.frames_mean("D_f_mean") / r.eta),
            ("theta_big", "~0.2", lambda r: r.frames_mean("theta_big")),
            ("theta_big,id,shr", "~0.1", lambda r: r.transitions_mean("theta_big_id_shr")),
            ("theta_big,br / theta_br", "~0.6",
             lambda r: r.transitions_ratio("theta_big_br", "theta_br")),
            ("theta_big,id,gro / theta_id,gro", "~0.2",
             lambda r: r.transitions_ratio("theta_big_id_gro", "theta_id_gro")),
            ("mean Delta t_big,gro (growing)", "~4.8", big_growth_mean),
            ("mean time big and whole", "-", big_whole_mean),
            ("theta_id,gro / theta_id,shr", ">> 1",
             gro_shr_ratio)]
    lines = ["| run (role) | contacts | window | " + " | ".join(c for c, _, _ in cols) + " |",
             "|---|---|---|" + "---|" * len(cols),
             "| the paper | soft | equilibrium | " + " | ".join(p for _, p, _ in cols) + " |"]
    for rs in _run_groups(realisations, lambda r: r.case == "Flo9" and r.role != "ladder"):
        s = rs[0].summary
        lines.append(f"| {rs[0].series} ({rs[0].role}) | {s['rung']['contact']} | "
                     f"{_window_label(rs, provisional='')} | "
                     + " | ".join(str(spread([f(r) for r in rs], rs)) for _, _, f in cols) + " |")
    return "\n".join(lines)


def ladder_table(realisations: list[Realisation]) -> str:
    """The fidelity rungs of each case against its most faithful rung
    (:func:`coupler.reproduction.ladder.compare_rungs`): window means with seed spread,
    their differences, the cost per realisation, the error bound and the verdict."""
    lines = ["| case | rung | run (realisations) | window | "
             + " | ".join(f"{n} (difference)" for n, _ in LADDER_STATS)
             + " | wall per 1000 T0 and realisation (h) | error bound | verdict |",
             "|---|---|---|---|" + "---|" * len(LADDER_STATS) + "---|---|---|"]
    for case, rows in compare_rungs(realisations).items():
        for row in rows:
            cells = []
            for name, _ in LADDER_STATS:
                m, ref = row.stats[name], row.ref_stats[name]
                cells.append(f"{m} (reference)" if row.reference else
                             f"{m} ({100 * row.difference(name):+.1f}% of {ref.mean:.4g})"
                             if ref.mean else f"{m}")
            cost = (f"{row.cost}" if row.reference else
                    f"{row.cost} ({row.cost_ratio:.2f} x)")
            bound = "-" if row.reference else f"{100 * row.bound():.1f}%"
            lines.append(f"| {case} | {row.label} | {row.series} ({len(row.realisations)}) | "
                         f"{row.window} | " + " | ".join(cells)
                         + f" | {cost} | {bound} | {row.verdict} |")
    if len(lines) == 2:
        lines.append("| (no case with several rungs yet) |" + " |" * (len(LADDER_STATS) + 6))
    return "\n".join(lines)


def _calibrations(r: Realisation) -> dict:
    """The section-5 models calibrated on one realisation (coupler model calibrate), and
    the paper's Flo4 coefficients applied to it unchanged."""
    from ..models.calibration import calibrate, r_squared
    from ..models.fractal import k2_from_characteristic, k2_from_st_co_g
    from ..models.paper_cases import paper_case
    from ..models.variable_nf import present_model
    from .model_rules import model_frames
    params = paper_case(r.case)
    frames = model_frames(r)
    present = calibrate(frames, params, "present")
    combined = calibrate(frames, params, "combined")
    paper = present_model(params, frames["time"], clip_to_compact=True)
    return {"k2": present.k2_fit.k2, "k2_r2": present.k2_fit.r_squared,
            "k2_law": float(k2_from_st_co_g(params.St, params.Co, params.G)),
            "k2_char": float(k2_from_characteristic(params.St_char, params.Co_char)),
            "a1": present.coefficients["a1"], "a2": present.coefficients["a2"],
            "a3": present.coefficients["a3"], "present_r2": present.r_squared["D_f_mean"],
            "c_a1": combined.coefficients["a1"], "c_a2": combined.coefficients["a2"],
            "combined_r2": combined.r_squared["D_f_mean"],
            "paper_r2": r_squared(frames["D_f_mean"], paper.D_f)}


def models_table(realisations: list[Realisation]) -> str:
    """Per case and run (not the ladder's): k_2 fitted and from the paper's two laws; the
    present and combined models calibrated on our D_f(t) against the paper's Flo4
    coefficients; how well the paper's coefficients reproduce our D_f(t)."""
    lines = ["| case | run (role) | k_2 fitted (R^2) | k_2 of eq:fitting_k2 / "
             "eq:fitting_k2_char | present model a_1, a_2, a_3 (R^2 of D_f) | combined model "
             "a_1, a_2 (R^2 of D_f) | paper's a_1 = 8, a_2 = 0.5, a_3 = 1: R^2 of D_f |",
             "|---|---|---|---|---|---|---|",
             "| Flo4 | the paper | - | - | 8, 0.5, 1 | 2, 0.5 | - |"]
    for rs in _run_groups(realisations, lambda r: r.role != "ladder"):
        s = rs[0].summary
        try:
            cal = [_calibrations(r) for r in rs]
        except (ValueError, RuntimeError) as err:    # too few flocs to fit, say
            lines.append(f"| {s['paper_case']} | {rs[0].series} ({rs[0].role}) | "
                         f"no calibration: {_cell(err)} | | | | |")
            continue
        sp = {k: spread([c[k] for c in cal], rs) for k in cal[0]}
        lines.append(f"| {s['paper_case']} | {rs[0].series} ({rs[0].role}) | "
                     f"{sp['k2']} (R^2 {min(c['k2_r2'] for c in cal):.2f}) | "
                     f"{cal[0]['k2_law']:.3g} / {cal[0]['k2_char']:.3g} | "
                     f"{sp['a1']}, {sp['a2']}, {sp['a3']} ({min(c['present_r2'] for c in cal):.3f})"
                     f" | {sp['c_a1']}, {sp['c_a2']} ({min(c['combined_r2'] for c in cal):.3f}) | "
                     f"{sp['paper_r2']} |")
    return "\n".join(lines)


def claims_table(outcomes) -> str:
    lines = ["| # | finding | where | cases | the paper | paper's value | ours (mean ± sd "
             "(realisations)) | verdict | how judged |", "|---|---|---|---|---|---|---|---|---|---|"]
    for i, (c, o) in enumerate(outcomes, 1):
        lines.append(f"| {i} | `{c.id}` | {_cell(c.section)}; {_cell(c.refs)} | {c.cases} | "
                     f"{_cell(c.statement)} | {_cell(c.paper)} | {_cell(o.ours)} | "
                     f"**{o.verdict}** | {_cell(o.note)} |")
    return "\n".join(lines)


def verdict_counts(outcomes) -> str:
    counts = {v: sum(o.verdict == v for _, o in outcomes) for v in VERDICTS}
    never = sum(o.note.startswith(NOT_JUDGED) for _, o in outcomes)
    return (f"{len(outcomes)} findings: " + ", ".join(f"{n} {v}" for v, n in counts.items())
            + (f" ({never} of them for good: no statistic of ours judges them)" if never
               else "") + ".")


def sweep_figures(data: dict, everything: list[Realisation], fig_dir: str) -> list[str]:
    """reproduction/sweep_<sweep>.png for every sweep with a case in the campaign (``data``),
    reproduction/size_distributions.png, and reproduction/flo9_against_paper.png from every
    Flo9 run (``everything``)."""
    os.makedirs(fig_dir, exist_ok=True)
    written = []
    for sweep, cases in SWEEPS.items():
        # a sweep's cases may sit on different grids (the ladder's adequate rungs)
        have = {c + (f", {g}^3" if (g := data[c][0].summary["rung"]["grid"]) else ""):
                [r.path for r in data[c]] for c in cases if data.get(c)}
        if not have:
            continue
        slug = re.sub(r"[^a-z0-9]+", "_", sweep.lower()).strip("_")
        written.append(plot_comparison({c: combine(p) for c, p in have.items()},
                                       os.path.join(fig_dir, f"sweep_{slug}.png"),
                                       title=f"{sweep} sweep ({', '.join(cases)})"
                                       if len(cases) > 2 else ", ".join(cases)))
    if data:
        written.append(_size_figure(data, os.path.join(fig_dir, "size_distributions.png")))
    flo9 = [r for r in everything if r.case == "Flo9"]
    if flo9:
        written.append(_flo9_figure(flo9, os.path.join(fig_dir, "flo9_against_paper.png")))
    return written


def _windowed(t, y, width: float = 30.0):
    """Running mean of ``y`` over ``width`` (T0) of its times (the transitions scatter)."""
    out = np.full(y.size, np.nan)
    for i, ti in enumerate(t):
        m = np.abs(t - ti) <= width / 2
        out[i] = np.nanmean(y[m])
    return out


def _plot_mean_and_spread(ax, rs: list[Realisation], series, **line):
    """One line on ``ax``: the mean over the realisations ``rs`` of ``series(r) -> (t, y)``
    at their common times (the realisations of one run share them), the sample standard
    deviation shaded where there are several."""
    # early on no floc breaks or stretches: ratios 0/0, means of nothing (NaN)
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        curves = [series(r) for r in rs]
        n = min(c[0].size for c in curves)
        t = np.asarray(curves[0][0][:n])
        ys = np.array([c[1][:n] for c in curves])
        mean = np.nanmean(ys, axis=0)
        sd = np.nanstd(ys, axis=0, ddof=1) if len(rs) > 1 else None
    drawn, = ax.plot(t, mean, **line)
    if sd is not None:
        ax.fill_between(t, mean - sd, mean + sd, color=drawn.get_color(), alpha=0.25, lw=0)


def ladder_figures(realisations: list[Realisation], fig_dir: str) -> list[str]:
    """For every case with several rungs (:func:`coupler.reproduction.ladder.compare_rungs`):
    reproduction/ladder_<case>.png, the statistics of the ladder table against time, one
    line per rung (mean of its realisations, seed spread shaded), the most faithful rung in
    black; and reproduction/ladder_pareto_<case>.png (:func:`_pareto_figure`)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = [("$N_f$", lambda r: (r.frames["time"], r.frames["N_f"])),
              (r"$\overline{D}_f/\eta$",
               lambda r: (r.frames["time"], r.frames["D_f_mean"] / r.eta)),
              (r"$\overline{n}_{f,lar}$", lambda r: (r.frames["time"], r.frames["n_f_lar_mean"])),
              (r"$\theta_{big}$", lambda r: (r.frames["time"], r.frames["theta_big"]))]
    os.makedirs(fig_dir, exist_ok=True)
    written = []
    for case, rows in compare_rungs(realisations).items():
        fig, axs = plt.subplots(1, len(panels), figsize=(4.0 * len(panels), 4.2))
        for ax, (label, series) in zip(axs, panels):
            for row in rows:
                _plot_mean_and_spread(ax, row.realisations, series, lw=1.0,
                                      label=f"{row.label}: {row.series} ({len(row.realisations)})",
                                      **({"color": "k"} if row.reference else {}))
            ax.set(xlabel="$t$ ($T_0$)", ylabel=label)
        axs[0].set_yscale("log")                     # the slow approach to the plateau
        handles, labels = axs[0].get_legend_handles_labels()
        fig.legend(handles, labels, fontsize=7, title="rung: run (realisations)",
                   title_fontsize=7, loc="lower center", ncol=2, frameon=False)
        fig.suptitle(f"{case}: the fidelity rungs against time (black: the most faithful; "
                     "seed spread shaded)", fontsize=9)
        fig.tight_layout(rect=(0.0, 0.16, 1.0, 1.0))
        path = os.path.join(fig_dir, f"ladder_{case}.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written += [path, _pareto_figure(case, rows,
                                         os.path.join(fig_dir, f"ladder_pareto_{case}.png"))]
    return written


def _pareto_figure(case: str, rows, path: str) -> str:
    """Cost against accuracy of a case's rungs: the wall time per realisation relative to the
    reference rung's over the same times (the runs' spread as bars) against the largest
    |difference| from the reference rung over the ladder's statistics, its bar reaching the
    error bound (the difference plus twice the combined seed spread). Filled: judged
    (adequate green, differs red); open: pending. Numbered, with the rungs in the legend."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    colours = {"reference": "k", "adequate": "tab:green", "differs": "tab:red"}
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    for i, row in enumerate(rows, 1):
        y = 0.0 if row.reference else 100 * max(abs(row.difference(s)) for s, _ in LADDER_STATS)
        top = 0.0 if row.reference else 100 * row.bound() - y
        verdict = row.verdict.split(" ")[0]
        colour = colours.get(verdict, "0.5")
        x, dx = row.cost_ratio, row.cost.sd / row.ref_cost.mean
        ax.errorbar([x], [y], xerr=[[dx], [dx]], yerr=[[0.0], [top]],
                    fmt="*" if row.reference else "o", ms=10, color=colour,
                    mfc=colour if verdict in colours else "white", capsize=3,
                    label=f"{i}: {row.label}; {row.series} ({len(row.realisations)}, "
                          f"{row.window}): {verdict}")
        ax.annotate(str(i), (x, y), xytext=(7, 3), textcoords="offset points", fontsize=9)
    ax.set_xscale("log")
    ax.set(xlabel="wall time per realisation / the reference rung's, over the same times "
                  "(the runs' CPUs: runs table)",
           ylabel="largest |difference| from the reference rung (%)",
           title=f"{case}: fidelity rungs, cost against accuracy (bars to the error bound)")
    ax.set_ylim(bottom=-0.5)
    ax.margins(x=0.25)
    ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _flo9_figure(realisations: list[Realisation], path: str) -> str:
    """flo9_against_paper.png: N_f, mean D_f/eta, theta_big and the big flocs' shares of
    breakage and of stretching against time, for every Flo9 run of the results (the
    campaign's seeds as mean and spread, others as lines), with the paper's values."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    runs: dict[tuple, list[Realisation]] = {}
    for r in realisations:
        if r.role == "ladder":
            continue
        runs.setdefault((r.role, r.series), []).append(r)
    panels = [
        ("$N_f$", lambda r: (r.frames["time"], r.frames["N_f"]), None),
        (r"$\overline{D}_f/\eta$", lambda r: (r.frames["time"], r.frames["D_f_mean"] / r.eta),
         (1.0, "paper: below 1")),
        (r"$\theta_{big}$", lambda r: (r.frames["time"], r.frames["theta_big"]),
         (0.2, "paper: about 0.2")),
        (r"$\theta_{big,br}/\theta_{br}$", lambda r: (
            r.transitions["t_start"], _windowed(r.transitions["t_start"],
                                                r.transitions["theta_big_br"]
                                                / r.transitions["theta_br"])),
         (0.6, "paper: about 0.6")),
        (r"$\theta_{big,id,gro}/\theta_{id,gro}$", lambda r: (
            r.transitions["t_start"], _windowed(r.transitions["t_start"],
                                                r.transitions["theta_big_id_gro"]
                                                / r.transitions["theta_id_gro"])),
         (0.2, "paper: about 0.2"))]
    fig, axs = plt.subplots(1, len(panels), figsize=(4.0 * len(panels), 3.6))
    for ax, (label, series, paper) in zip(axs, panels):
        for i, ((role, run), rs) in enumerate(sorted(runs.items())):
            contact = rs[0].summary["rung"]["contact"]
            name = f"{run} ({role}, {contact} contacts, {len(rs)})"
            _plot_mean_and_spread(ax, rs, series, lw=1.2 if role == "campaign" else 0.9,
                                  ls="-" if role == "campaign" else "--", label=name)
        if paper is not None:
            ax.axhline(paper[0], c="k", lw=0.8, ls=":")
            ax.annotate(paper[1], (0.02, paper[0]), xycoords=("axes fraction", "data"),
                        xytext=(0, 3), textcoords="offset points", fontsize=7)
        ax.set(xlabel="$t$ ($T_0$)", ylabel=label)
    axs[0].legend(fontsize=6, title="run (role, contacts, realisations)", title_fontsize=6)
    fig.suptitle("Flo9 against the paper's section 4.6 (running means over 30 T0 for the "
                 "shares; the seeds' spread shaded)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _size_figure(data: dict, path: str) -> str:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    for case in sorted(data, key=lambda c: int(c[3:])):
        for i, r in enumerate(data[case]):
            s = r.sizes
            if not s:
                continue
            x = 0.5 * (s["Df_over_Dp_lo"] + s["Df_over_Dp_hi"])
            ok = s["count"] > 0
            ax.semilogy(x[ok], s["pdf"][ok], "o-", ms=3, lw=1,
                        label=case if i == 0 else None,
                        color=f"C{sorted(data, key=lambda c: int(c[3:])).index(case)}",
                        alpha=0.8)
    ax.set(xlabel=r"$D_f/D_p$", ylabel="PDF (per unit $D_f/D_p$)",
           title="size distributions over t >= t_eq (provisional without a plateau),\n"
                 "one line per realisation")
    ax.title.set_fontsize(9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def replace_block(text: str, name: str, body: str, path: str) -> str:
    """``text`` with the block ``name`` replaced by ``body``."""
    pattern = re.compile(rf"(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)", re.S)
    if not pattern.search(text):
        raise ValueError(f"{path}: no block '<!-- BEGIN {name} -->' ... "
                         f"'<!-- END {name} -->' to fill")
    return pattern.sub(lambda m: m.group(1) + body.rstrip() + "\n" + m.group(2), text)


def _render(everything: list[Realisation], doc_text: str, doc_path: str) -> str:
    outcomes = evaluate_all(campaign_by_case(everything))
    blocks = {"runs": runs_table(everything), "equilibrium": equilibrium_table(everything),
              "models": models_table(everything), "constraint": constraint_table(everything),
              "ladder": ladder_table(everything),
              "claims": claims_table(outcomes), "verdicts": verdict_counts(outcomes)}
    for name in BLOCKS:
        doc_text = replace_block(doc_text, name, blocks[name], doc_path)
    return doc_text


def render(results_dir: str, doc_text: str, doc_path: str = "reproduction.md") -> str:
    """The document text with its generated blocks filled from ``results_dir``."""
    return _render(load_all(results_dir), doc_text, doc_path)


def write_report(results_dir: str, doc_path: str, figures: bool = True) -> list[str]:
    """Rewrite the generated blocks of ``doc_path`` (and the figures beside it) from
    ``results_dir`` (read once); returns the files written."""
    everything = load_all(results_dir)
    with open(doc_path) as fh:
        text = fh.read()
    write_text_atomic(doc_path, _render(everything, text, doc_path))
    written = [doc_path]
    if figures:
        fig_dir = os.path.join(os.path.dirname(doc_path) or ".", "reproduction")
        written += sweep_figures(campaign_by_case(everything), everything, fig_dir)
        written += ladder_figures(everything, fig_dir)
    return written
