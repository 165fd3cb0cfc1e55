"""``coupler model``: the flocculation models of the paper's section 5.

Sub-actions::

    coupler model cases                      the paper's cases with St_char, Co_char, k_2 ...
    coupler model predict --case Flo4        D_f(t), n_f(t) of each model (CSV + PNG)
    coupler model calibrate FRAMES.csv --case Flo4   fit k_2, a_1, a_2, a_3 to one run
    coupler model refit-k2 RUNS.csv          refit the k2(St, Co, G) law / the k2(St_char, Co_char) law over runs
    coupler model maggi [DATA.csv]           appendix A conversion and the comparison of n_f models (paper appendix A)
"""
from __future__ import annotations

import argparse
import csv
import os
import sys

import numpy as np

from . import on_rank_0

PAPER_A = {"a1": 8.0, "a2": 0.5, "a3": 1.0}          # present model, calibrated on Flo4
PAPER_COMBINED = {"a1": 2.0, "a2": 0.5, "k1": 1.0}  # combined model, calibrated on Flo4


def register(sub) -> None:
    p = sub.add_parser("model", help="the paper's flocculation models: predict, calibrate, refit, Maggi",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    actions = p.add_subparsers(dest="model_action", metavar="ACTION")
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])

    c = actions.add_parser("cases", help="list the paper's cases with derived model inputs")
    c.set_defaults(func=on_rank_0(run_cases))

    pr = actions.add_parser("predict", help="D_f(t), n_f(t) of the present, combined and Zhao 2020 models",
                            description="Predict mean floc size and fractal dimension vs time for "
                                        "one parameter set; writes predictions.csv and "
                                        "model_comparison.png (the layout of the paper's model comparison).")
    _add_params(pr)
    pr.add_argument("--a1", type=float, default=PAPER_A["a1"], help="present model a1 (paper: 8)")
    pr.add_argument("--a2", type=float, default=PAPER_A["a2"], help="present model a2 (paper: 0.5)")
    pr.add_argument("--a3", type=float, default=PAPER_A["a3"], help="present model a3 (paper: 1)")
    pr.add_argument("--combined-a1", type=float, default=PAPER_COMBINED["a1"], help="combined model a1 (paper: 2)")
    pr.add_argument("--combined-a2", type=float, default=PAPER_COMBINED["a2"], help="combined model a2 (paper: 0.5)")
    pr.add_argument("--k1", type=float, default=PAPER_COMBINED["k1"], help="combined model k1 (paper: 1)")
    pr.add_argument("--robustness", type=float, nargs="*", default=[2.0, 32.0], metavar="A1",
                    help="extra present-model curves with these a1 (paper: 2 32; none: empty)")
    pr.add_argument("--zhao-nf", type=float, default=2.0,
                    help="constant n_f of the Zhao et al. (2020) curve (default 2; 0: omit)")
    pr.add_argument("--t-end", type=float, help="last time [T0] (default: 5/|b| or the data's end)")
    pr.add_argument("--points", type=int, default=400, help="number of output times")
    pr.add_argument("--frames", help="overlay simulation frames.csv (from coupler analyse)")
    pr.add_argument("--clip", action="store_true", help="cap n_f at 3 instead of failing")
    pr.add_argument("--out", default=".", help="output directory (default: .)")
    pr.set_defaults(func=on_rank_0(run_predict))

    ca = actions.add_parser("calibrate", help="fit k2, a1, a2, a3 to a run's frames.csv",
                            description="Fit n_f = (D_f/D_p)^k2 and the coefficients of the present "
                                        "and the combined model to one run; writes "
                                        "calibration.png and nf_vs_Df.png.")
    ca.add_argument("frames", help="frames.csv written by `coupler analyse`")
    _add_params(ca)
    ca.add_argument("--target", choices=("Df", "Np"), default="Df",
                    help="fit a1, a2 to D_f_mean(t) (paper, default) or to N_p_mean(t)")
    ca.add_argument("--nf-column", default="n_f_mean", choices=("n_f_mean", "n_f_lar_mean"),
                    help="fractal-dimension column for the k2 fit (default n_f_mean)")
    ca.add_argument("--t0", type=float, default=0.0, help="time of particle release [T0] (subtracted)")
    ca.add_argument("--out", default=".", help="output directory (default: .)")
    ca.set_defaults(func=on_rank_0(run_calibrate))

    rf = actions.add_parser("refit-k2", help="refit the exponents of the k2(St, Co, G) law across runs",
                            description="RUNS.csv has one row per run: a column k2, or a column "
                                        "frames (path, relative to RUNS.csv) to fit k2 from; and "
                                        "either a column case (paper case name) or St, Co, G (and "
                                        "Re, eta, rho_s for the refit of the k2(St_char, Co_char) law).")
    rf.add_argument("runs", help="CSV table of runs")
    rf.add_argument("--space", choices=("linear", "log"), default="linear",
                    help="least squares in k2 (default, as the paper's R^2) or in ln k2")
    rf.add_argument("--nf-column", default="n_f_mean", choices=("n_f_mean", "n_f_lar_mean"))
    rf.add_argument("--out", default=".", help="output directory for k2_refit.png (default: .)")
    rf.set_defaults(func=on_rank_0(run_refit))

    mg = actions.add_parser("maggi", help="appendix A conversion of Maggi (2007) data; the comparison of n_f models (paper appendix A)",
                            description="Convert (D_f_over_D_p, n_f_ori) rows of DATA.csv to the n_f = 1 "
                                        "convention (or back with --inverse, columns D_f_over_D_p, "
                                        "n_f) and plot them with Khelifa & Hill and the new relation.")
    mg.add_argument("data", nargs="?", help="CSV with columns D_f_over_D_p and n_f_ori (or n_f)")
    mg.add_argument("--inverse", action="store_true", help="convert n_f back to n_f,ori")
    mg.add_argument("--Dp", type=float, default=5e-6, help="primary particle diameter [m] (5e-6)")
    mg.add_argument("--rho-p", type=float, default=2650.0, help="particle density [kg/m^3]")
    mg.add_argument("--rho-f", type=float, default=1000.0, help="fluid density [kg/m^3]")
    mg.add_argument("--mu", type=float, default=1e-3, help="dynamic viscosity [Pa s]")
    mg.add_argument("--A-H", type=float, default=1e-20, help="Hamaker constant [J]")
    mg.add_argument("--c", type=float, default=0.5, help="sediment concentration [g/L] (-> phi_p)")
    mg.add_argument("--G", type=float, nargs="+", default=[5.0, 40.0], help="shear rates [1/s]")
    mg.add_argument("--a3", type=float, nargs="+", default=[4e-6, 4e-5],
                    help="a3 of the n_f(D_f) relation per shear rate (paper: 4e-6 at 5/s, 4e-5 at 40/s)")
    mg.add_argument("--out", default=".", help="output directory (default: .)")
    mg.set_defaults(func=on_rank_0(run_maggi))


def _add_params(p) -> None:
    g = p.add_argument_group(
        "case parameters (dimensionless); precedence: flags > --turbulence > --case")
    g.add_argument("--case", help="paper case Flo1 ... Flo15 (the paper's table of flocculation cases)")
    g.add_argument("--turbulence", metavar="SUMMARY.json",
                   help="summary.json of `coupler turbulence`: takes Re, eta, G, and u_rms for St")
    g.add_argument("--Re", type=float, help="Reynolds number U0 L0/nu")
    g.add_argument("--eta", type=float, help="Kolmogorov length [L0]")
    g.add_argument("--G", type=float, help="shear rate [1/T0] (default 1/(Re eta^2))")
    g.add_argument("--rho-s", type=float, help="density ratio rho_p/rho_f")
    g.add_argument("--Co", type=float, help="cohesive number")
    g.add_argument("--St", type=float, help="Kolmogorov Stokes number (only for the k2(St, Co, G) law)")
    g.add_argument("--Dp", type=float, help="particle diameter [L0] (0.008)")
    g.add_argument("--N", type=int, help="number of particles (10000)")
    g.add_argument("--phi-p", type=float, help="particle volume fraction (2.68e-3)")
    g.add_argument("--W", type=float, help="settling velocity [U0] (0)")
    g.add_argument("--Np-in", type=float, help="initial particles per floc (1)")


def _turbulence_summary(path) -> dict:
    """Re, eta, G, u_rms from the summary.json written by `coupler turbulence`."""
    import json

    if not os.path.isfile(path):
        raise FileNotFoundError(f"turbulence summary not found: {path}")
    with open(path) as fh:
        try:
            summary = json.load(fh)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path}: not valid JSON ({exc})") from None
    missing = [k for k in ("Re", "eta", "G", "u_rms") if k not in summary]
    if missing:
        raise ValueError(f"{path}: missing key(s) {', '.join(missing)}")
    values = {k: float(summary[k]) for k in ("Re", "eta", "G", "u_rms")}
    bad = [k for k, v in values.items() if not np.isfinite(v)]
    if bad:
        raise ValueError(f"{path}: {', '.join(bad)} not finite (window too short?)")
    return values


def _params_from_args(args):
    from dataclasses import asdict

    from coupler.models.paper_cases import paper_case
    from coupler.models.parameters import FlocParameters, kolmogorov_stokes, shear_rate

    values = asdict(paper_case(args.case)) if args.case else {"name": "custom"}
    u_rms = None
    if args.turbulence:
        turb = _turbulence_summary(args.turbulence)
        u_rms = turb.pop("u_rms")
        values.update(turb)
        values.pop("St", None)          # the table's St belongs to the paper's flow
    explicit = {"Re": args.Re, "eta": args.eta, "G": args.G, "rho_s": args.rho_s, "Co": args.Co,
                "St": args.St, "D_p": args.Dp, "N": args.N, "phi_p": args.phi_p, "W": args.W,
                "N_p_in": args.Np_in}
    values.update({k: v for k, v in explicit.items() if v is not None})
    missing = [f"--{k.replace('_', '-')}" for k in ("Re", "eta", "rho_s", "Co") if k not in values]
    if missing:
        raise ValueError(f"give --case FloN, or {', '.join(missing)}")
    values.setdefault("G", shear_rate(values["Re"], values["eta"]))
    if u_rms is not None and args.St is None:   # eq:defination_St with the run's own u_rms
        values["St"] = kolmogorov_stokes(values["rho_s"], values.get("D_p", 0.008), values["eta"],
                                         u_rms, values["Re"])
    return FlocParameters(**values)


def _fail(message: str) -> int:
    print(f"coupler model: error: {message}", file=sys.stderr)
    return 2


def _describe(params) -> str:
    from coupler.models.fractal import k2_from_characteristic, k2_from_st_co_g

    k2_fit = f"{float(k2_from_st_co_g(params.St, params.Co, params.G)):.4g}" if params.St else "n/a (no St)"
    return (f"case {params.name or '-'}: Re={params.Re:g} eta={params.eta:g} G={params.G:g} "
            f"rho_s={params.rho_s:g} Co={params.Co:g} St={params.St if params.St else '-'} "
            f"D_p={params.D_p:g} N={params.N} phi_p={params.phi_p:g} W={params.W:g}\n"
            f"  u_char={params.u_char:.4g} St_char={params.St_char:.4g} Co_char={params.Co_char:.4g} "
            f"D_p/eta={params.D_p_char:.4g}\n"
            f"  k2: the k2(St, Co, G) law {k2_fit}, the k2(St_char, Co_char) law "
            f"{float(k2_from_characteristic(params.St_char, params.Co_char)):.4g}")


def run_cases(args) -> int:
    from coupler.models.fractal import k2_from_characteristic, k2_from_st_co_g
    from coupler.models.paper_cases import all_paper_cases
    from coupler.models.variable_nf import MODEL_LIST, present_model
    from coupler.models.zhao2020 import equilibrium_np, growth_rate

    print("Models of the paper")
    for name, parts, predicts in MODEL_LIST:
        print(f"  {name:26s} {predicts:18s} {parts}")
    print("\nPaper cases (the paper's table of flocculation cases) and model inputs; N_p,eq, b, D_f,eq, n_f,eq: "
          "present model with a1=8, a2=0.5, a3=1")
    head = ("case", "St_char", "Co_char", "D_p/eta", "k2_fit", "k2_char", "N_p,eq", "b", "D_f,eq/D_p", "n_f,eq")
    print(" ".join(f"{h:>10s}" for h in head))
    for p in all_paper_cases():
        N_eq, b = equilibrium_np(p, PAPER_A["a1"]), growth_rate(p, PAPER_A["a2"])
        try:
            eq = present_model(p, [50.0 / abs(b)], **PAPER_A)
            d_eq, n_eq = f"{eq.D_f_over_D_p[0]:10.4g}", f"{eq.n_f[0]:10.4g}"
        except ValueError as exc:
            d_eq, n_eq = f"{'-':>10s}", f"{'>3':>10s}" if "n_f > 3" in str(exc) else "error"
        print(f"{p.name:>10s} {p.St_char:10.4g} {p.Co_char:10.4g} {p.D_p_char:10.4g} "
              f"{float(k2_from_st_co_g(p.St, p.Co, p.G)):10.4g} "
              f"{float(k2_from_characteristic(p.St_char, p.Co_char)):10.4g} {N_eq:10.4g} "
              f"{b:10.3e} {d_eq} {n_eq}")
    return 0


def _write_csv(path, columns: dict) -> str:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    names = list(columns)
    rows = np.column_stack([np.asarray(columns[n], float) for n in names])
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(names)
        writer.writerows([[f"{v:.10g}" for v in row] for row in rows])
    return path


def run_predict(args) -> int:
    from coupler.models.frames_io import read_frames
    from coupler.models.plots import plot_model_comparison
    from coupler.models.variable_nf import combined_model, present_model
    from coupler.models.zhao2020 import equilibrium_np, growth_rate, zhao2020_model

    try:
        params = _params_from_args(args)
        data = read_frames(args.frames) if args.frames else None
        if args.points < 2:
            raise ValueError("--points must be >= 2")
        if args.t_end is not None and not args.t_end > 0.0:
            raise ValueError(f"--t-end must be > 0, got {args.t_end}")
        # default: until N_p is within ~e^-5 of N_p,eq (eq:Our new model Np,local needs
        # e^(b t) << 1/N_p,eq), or the end of the data
        t_end = args.t_end or (float(data["time"].max()) if data is not None else
                               (5.0 + np.log(equilibrium_np(params, max([args.a1] + args.robustness))))
                               / abs(growth_rate(params, args.a2)))
        t = np.linspace(0.0, t_end, args.points)
        clip = args.clip
        preds = [present_model(params, t, args.a1, args.a2, args.a3, clip_to_compact=clip),
                 combined_model(params, t, args.combined_a1, args.combined_a2, args.k1, clip_to_compact=clip)]
        preds += [present_model(params, t, a1, args.a2, args.a3, clip_to_compact=clip)
                  for a1 in args.robustness]
        if args.zhao_nf:
            preds.append(zhao2020_model(params, t, args.a1, args.a2, args.zhao_nf))
    except (ValueError, KeyError, FileNotFoundError) as exc:
        return _fail(str(exc).strip("'\""))

    print(_describe(params))
    for pred in preds:
        print(f"  {pred.label:52s} N_p,eq={pred.N_p[-1]:9.4g} D_f/D_p(t_end)={pred.D_f_over_D_p[-1]:7.4g} "
              f"n_f(t_end)={pred.n_f[-1]:6.4f}")
    print(f"\n{'t':>10s} " + " ".join(f"{'D_f/D_p':>9s} {'n_f':>6s}" for _ in preds[:2])
          + "   (present, combined)")
    for i in np.linspace(0, t.size - 1, 11).astype(int):
        print(f"{t[i]:10.4g} " + " ".join(f"{p.D_f_over_D_p[i]:9.4f} {p.n_f[i]:6.4f}" for p in preds[:2]))

    columns = {"t": t}
    for k, pred in enumerate(preds):
        tag = f"{k}_{pred.name.split()[0].lower()}"
        columns.update({f"N_p_{tag}": pred.N_p, f"D_f_{tag}": pred.D_f, f"n_f_{tag}": pred.n_f})
    csv_path = _write_csv(os.path.join(args.out, "predictions.csv"), columns)
    png = plot_model_comparison(preds, os.path.join(args.out, "model_comparison.png"), data,
                                params.D_p, title=f"{params.name}: models of section 5")
    print(f"\nwrote {csv_path} (columns: {', '.join(columns)})\nwrote {png}")
    return 0


def run_calibrate(args) -> int:
    from coupler.models.calibration import calibrate
    from coupler.models.fractal import khelifa_k2, power_law_nf
    from coupler.models.frames_io import MODEL_COLUMNS, read_frames
    from coupler.models.plots import plot_model_comparison, plot_nf_vs_size
    from coupler.models.variable_nf import combined_model, present_model

    try:
        params = _params_from_args(args)
        columns = MODEL_COLUMNS + ((args.nf_column,) if args.nf_column not in MODEL_COLUMNS else ())
        frames = read_frames(args.frames, columns)
        frames["time"] = frames["time"] - args.t0
        results = [calibrate(frames, params, model, args.target, args.nf_column)
                   for model in ("present", "combined")]
    except (ValueError, KeyError, FileNotFoundError, RuntimeError) as exc:
        return _fail(str(exc).strip("'\""))

    print(_describe(params))
    fit = results[0].k2_fit
    growth = results[0].growth_fit
    print(f"\nk2 fit of {args.nf_column} = (D_f/D_p)^k2 (n_f = k1 (D_f/D_p)^k2 with k1 = 1): k2 = {fit.k2:.4g}, "
          f"R^2 = {fit.r_squared:.3f} over {fit.n_points} frames")
    print(f"N_p(t) fit (the paper's N_p(t) model): N_p,eq = {growth.N_p_eq:.4g}, b = {growth.b:.4g}, "
          f"R^2 = {growth.r_squared:.3f}")
    for res in results:
        coeffs = ", ".join(f"{k} = {v:.4g}" for k, v in res.coefficients.items())
        r2 = ", ".join(f"{k} {v:.3f}" for k, v in res.r_squared.items())
        print(f"{res.model:9s} model (target {res.target}): {coeffs}; k2 = {res.k2:.4g}; R^2: {r2}")
        for note in res.notes:
            print(f"  note: {note}")
    print("paper (Flo4): present a1 = 8, a2 = 0.5, a3 = 1; combined a1 = 2, a2 = 0.5, k1 = 1")

    t = np.linspace(0.0, float(frames["time"].max()), 400)
    pres, comb = results
    preds = [present_model(params, t, **pres.coefficients),
             combined_model(params, t, comb.coefficients["a1"], comb.coefficients["a2"])]
    data = {"time": frames["time"], "D_f_mean": frames["D_f_mean"], args.nf_column: frames[args.nf_column]}
    png1 = plot_model_comparison(preds, os.path.join(args.out, "calibration.png"), data, params.D_p,
                                 title=f"{params.name}: calibrated on {os.path.basename(args.frames)}")
    d = frames["D_f_mean"] / params.D_p
    grid = np.linspace(1.0, max(float(np.nanmax(d)) * 1.1, 1.5), 200)
    png2 = plot_nf_vs_size(
        os.path.join(args.out, "nf_vs_Df.png"),
        data=[(f"simulation ({args.nf_column})", d, frames[args.nf_column])],
        curves=[(f"power-law fit k2 = {fit.k2:.3g} (R^2 {fit.r_squared:.2f})", grid, power_law_nf(grid, fit.k2)),
                (f"new relation, a3 = 1 (k2 = {pres.k2 / pres.coefficients['a3']:.3g})", grid,
                 power_law_nf(grid, pres.k2 / pres.coefficients["a3"])),
                (f"Khelifa & Hill, k1 = 1 (k2 = {khelifa_k2():.3g})", grid, power_law_nf(grid, khelifa_k2()))],
        title=f"{params.name}: fractal dimension vs size")
    print(f"wrote {png1}\nwrote {png2}")
    return 0


def _read_table(path) -> list[dict]:
    if not os.path.isfile(path):
        raise FileNotFoundError(f"runs table not found: {path}")
    with open(path, newline="") as fh:
        rows = [r for r in csv.DictReader(line for line in fh if not line.lstrip().startswith("#"))]
    if not rows:
        raise ValueError(f"{path}: no runs")
    return [{k.strip(): (v or "").strip() for k, v in r.items() if k} for r in rows]


def run_refit(args) -> int:
    from coupler.models.calibration import fit_k2, fit_k2_char_law, fit_k2_law
    from coupler.models.fractal import K2_CHAR_COEFFS, K2_FIT_COEFFS
    from coupler.models.frames_io import read_frames
    from coupler.models.paper_cases import paper_case
    from coupler.models.parameters import characteristic_cohesion, characteristic_stokes
    from coupler.models.plots import plot_k2_parity

    try:
        rows = _read_table(args.runs)
        base = os.path.dirname(os.path.abspath(args.runs))
        runs = []
        for i, row in enumerate(rows, start=2):
            where = f"{args.runs} row {i}"
            if row.get("case"):
                p = paper_case(row["case"])
                vals = {"St": p.St, "Co": p.Co, "G": p.G, "Re": p.Re, "eta": p.eta, "rho_s": p.rho_s,
                        "D_p": p.D_p}
            else:
                vals = {}
            for key in ("St", "Co", "G", "Re", "eta", "rho_s", "D_p"):
                if row.get(key):
                    vals[key] = float(row[key])
            vals.setdefault("D_p", 0.008)
            for key in ("St", "Co", "G"):
                if key not in vals:
                    raise ValueError(f"{where}: missing {key} (give it or a paper case)")
            if row.get("k2"):
                vals["k2"] = float(row["k2"])
            elif row.get("frames"):
                fpath = os.path.join(base, row["frames"])
                fr = read_frames(fpath, ("time", "D_f_mean", args.nf_column))
                vals["k2"] = fit_k2(fr["D_f_mean"] / vals["D_p"], fr[args.nf_column]).k2
            else:
                raise ValueError(f"{where}: needs a k2 or a frames column")
            vals["label"] = row.get("label") or row.get("case") or row.get("frames") or f"run {i - 1}"
            runs.append(vals)
        col = {k: np.array([r[k] for r in runs]) for k in ("St", "Co", "G", "k2")}
        law = fit_k2_law(col["St"], col["Co"], col["G"], col["k2"], args.space)
        have_char = all(all(k in r for k in ("Re", "eta", "rho_s")) for r in runs)
        char_law = None
        if have_char:
            St_c = np.array([characteristic_stokes(r["rho_s"], r["D_p"], r["eta"], r["Re"], r["G"]) for r in runs])
            Co_c = np.array([characteristic_cohesion(r["Co"], r["eta"], r["G"], r["Re"]) for r in runs])
            char_law = fit_k2_char_law(St_c, Co_c, col["k2"], args.space)
    except (ValueError, KeyError, FileNotFoundError) as exc:
        return _fail(str(exc).strip("'\""))

    print(f"{'run':>12s} {'St':>8s} {'Co':>10s} {'G':>7s} {'k2':>8s} {'law':>8s}")
    pred = law.predict(St=col["St"], Co=col["Co"], G=col["G"])
    for r, k in zip(runs, pred):
        print(f"{r['label']:>12s} {r['St']:8.4g} {r['Co']:10.3e} {r['G']:7.4g} {r['k2']:8.4g} {k:8.4g}")
    e = law.exponents
    c0, a0, b0, g0 = K2_FIT_COEFFS
    print(f"\nrefit of the k2(St, Co, G) law ({args.space} least squares, {law.n_runs} runs): "
          f"k2 = {law.prefactor:.3g} St^{e['St']:.3g} Co^{e['Co']:.3g} G^{e['G']:.3g}; "
          f"R^2 = {law.r_squared:.3f} (in ln k2: {law.r_squared_log:.3f})")
    print(f"  paper: k2 = {c0} St^{a0} Co^{b0} G^{g0}, R^2 = 0.97")
    if char_law is not None:
        e = char_law.exponents
        C, a0, b0 = K2_CHAR_COEFFS
        print(f"refit of the k2(St_char, Co_char) law: k2 = St_char^{e['St_char']:.3g} Co_char^{e['Co_char']:.3g} / "
              f"{1.0 / char_law.prefactor:.3g}; R^2 = {char_law.r_squared:.3f} (in ln k2: "
              f"{char_law.r_squared_log:.3f})")
        print(f"  paper: k2 = St_char^{a0} Co_char^{b0} / {C:.2g}, R^2 = 0.86")
    else:
        print("refit of the k2(St_char, Co_char) law skipped: give Re, eta and rho_s (or a paper case) for every run")
    if law.n_runs < 8:
        print(f"note: only {law.n_runs} runs for 4 coefficients; R^2 says little")
    laws = [(f"refit of the k2(St, Co, G) law (R^2 {law.r_squared:.2f})", pred)]
    if char_law is not None:
        laws.append((f"refit of the k2(St_char, Co_char) law (R^2 {char_law.r_squared:.2f})",
                     char_law.predict(St_char=St_c, Co_char=Co_c)))
    png = plot_k2_parity(os.path.join(args.out, "k2_refit.png"), col["k2"], laws,
                         [r["label"] for r in runs], title="k2 across runs")
    print(f"wrote {png}")
    return 0


def run_maggi(args) -> int:
    from coupler.models.fractal import k2_from_characteristic, khelifa_k2, new_relation_nf, power_law_nf
    from coupler.models.maggi import convert_maggi, invert_maggi
    from coupler.models.parameters import from_dimensional
    from coupler.models.plots import plot_nf_vs_size

    try:
        if len(args.G) != len(args.a3):
            raise ValueError(f"give one --a3 per --G ({len(args.G)} shear rates, {len(args.a3)} a3)")
        # c [g/L = kg/m^3] of particles of density rho_p occupies phi_p = c/rho_p.
        cases = [from_dimensional(D_p=args.Dp, rho_p=args.rho_p, rho_f=args.rho_f, mu=args.mu, G=G,
                                  A_H=args.A_H, phi_p=args.c / args.rho_p, name=f"G={G:g}/s")
                 for G in args.G]
        data = []
        if args.data:
            rows = _read_table(args.data)
            src = "n_f" if args.inverse else "n_f_ori"
            for key in ("D_f_over_D_p", src):
                if key not in rows[0]:
                    raise ValueError(f"{args.data}: missing column {key}")
            d = np.array([float(r["D_f_over_D_p"]) for r in rows])
            n_in = np.array([float(r[src]) for r in rows])
            n_out = invert_maggi(d, n_in) if args.inverse else convert_maggi(d, n_in)
    except (ValueError, KeyError, FileNotFoundError) as exc:
        return _fail(str(exc).strip("'\""))

    for G, p, a3 in zip(args.G, cases, args.a3):
        eta_um = (args.mu / (args.rho_f * G)) ** 0.5 * 1e6
        print(f"{p.name}: eta = {eta_um:.4g} um, St_char = {p.St_char:.4g}, Co_char = {p.Co_char:.4g}, "
              f"k2 (the n_f(D_f) relation, a3 = {a3:g}) = {float(k2_from_characteristic(p.St_char, p.Co_char, a3)):.4g}")
    print(f"Khelifa & Hill (n_f,char = 2 at D_f,char = 2000 um, k1 = 1): k2 = {khelifa_k2():.4g}")
    if args.data:
        out_name = "n_f_ori" if args.inverse else "n_f"
        path = _write_csv(os.path.join(args.out, "maggi_converted.csv"),
                          {"D_f_over_D_p": d, src: n_in, out_name: n_out})
        print(f"converted {len(d)} rows ({src} -> {out_name}); wrote {path}")
        data = [("Maggi (2007), converted" if not args.inverse else "converted", d,
                 n_in if args.inverse else n_out)]
    d_max = max(400.0, float(np.max(data[0][1])) * 1.2) if data else 400.0
    grid = np.geomspace(1.0, d_max, 300)
    curves = [(f"Khelifa & Hill, k1 = 1 (k2 = {khelifa_k2():.3g})", grid, power_law_nf(grid, khelifa_k2()))]
    for p, a3 in zip(cases, args.a3):
        curves.append((f"new relation, {p.name}, a3 = {a3:g}", grid,
                       new_relation_nf(grid, p.St_char, p.Co_char, a3)))
    png = plot_nf_vs_size(os.path.join(args.out, "maggi_comparison.png"), data, curves,
                          title="the comparison of n_f models (paper appendix A)", log_x=True)
    print(f"wrote {png}")
    return 0
