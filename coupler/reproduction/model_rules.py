"""How the findings of the paper's section 5 (the flocculation model with a variable
fractal dimension) are judged on our results: the k_2 of eq:power_nf_Df case by case and
across cases, and the present and combined models calibrated on our D_f(t).

Every rule returns an :class:`~coupler.reproduction.rules.Outcome`. The fits are those of
``coupler model`` (:mod:`coupler.models.calibration`, docs/models.md), applied to the
collected frames of each realisation as :func:`coupler.reproduction.report.models_table`
applies them.
"""
from __future__ import annotations

import numpy as np

from ..models.calibration import calibrate, fit_k2, fit_k2_char_law, fit_k2_law
from ..models.fractal import K2_CHAR_COEFFS, K2_FIT_COEFFS, k2_from_st_co_g, new_relation_nf
from ..models.paper_cases import paper_case
from ..models.variable_nf import present_model
from .results import Realisation, spread
from .rules import (PARAM, Outcome, _pending_run, _provisional, approx_verdict,
                    at_equilibrium, one_case, share_verdict, worst_verdict)

#: The 95th percentile of |n_f,model / n_f - 1| over a run's frames stands for the paper's
#: "maximum deviation" of eq:fitting_nf (a true maximum would be set by single frames).
DEVIATION_QUANTILE = 0.95
#: eq:fitting_nf is judged where flocs exist: frames with mean D_f above this many D_p.
#: A run none of whose frames gets there has no k_2 and no model calibration.
FLOCCED = 1.2


def model_frames(r: Realisation) -> dict:
    """The frames columns the models are calibrated on, ``D_f`` clipped at ``D_p`` (the
    rounding of single spheres in the recorded diameters). Raises ValueError where no
    frame's mean D_f exceeds :data:`FLOCCED` D_p: flocs of one or two particles have
    n_f = 1 (sec. 4.3), so with hardly any larger flocs n_f stays 1 and D_f near D_p, and
    neither k_2 nor the models' growth coefficients are determined (Flo1: mean D_f at most
    1.009 D_p, mean n_f at most 1.0001)."""
    frames = {k: r.frames[k] for k in ("time", "N_p_mean", "D_f_mean", "n_f_mean")}
    frames["D_f_mean"] = np.maximum(frames["D_f_mean"], r.d_p)
    largest = float(np.nanmax(frames["D_f_mean"])) / r.d_p
    if not largest > FLOCCED:
        raise ValueError(f"mean D_f at most {largest:.4g} D_p (needs > {FLOCCED:g}): too few "
                         f"flocs of three or more particles to fit")
    return frames


def k2_fit(r: Realisation):
    """eq:power_nf_Df (k_1 = 1) fitted to the run's (D_f/D_p, n_f) frames
    (:class:`~coupler.models.calibration.PowerLawFit`)."""
    f = model_frames(r)
    return fit_k2(f["D_f_mean"] / r.d_p, f["n_f_mean"])


def case_k2(r: Realisation) -> float:
    """k_2 of eq:power_nf_Df (k_1 = 1) fitted to the run's (D_f/D_p, n_f) frames."""
    return k2_fit(r).k2


def k2_power_law(cases: list[str]):
    """n_f = (D_f/D_p)^k_2 fits each case (k_1 = 1): R^2 >= 0.9 in every realisation; its
    k_2 beside what eq:fitting_k2 gives for the case."""
    def evaluate(data):
        have = [c for c in cases if data.get(c)]
        if not have:
            return _pending_run(cases)
        parts, good, total = [], 0, 0
        for c in have:
            try:
                fits = [k2_fit(r) for r in data[c]]
            except ValueError as err:      # no flocs to speak of: any k_2 fits
                parts.append(f"{c}: k_2 undetermined ({err})")
                continue
            total += len(fits)
            good += sum(f.r_squared >= 0.9 for f in fits)
            law = float(k2_from_st_co_g(PARAM[c]["St"], PARAM[c]["Co"], PARAM[c]["G"]))
            parts.append(f"{c}: k_2 {spread([f.k2 for f in fits], data[c])}, R^2 "
                         f"{min(f.r_squared for f in fits):.2f}; eq:fitting_k2 gives {law:.3g}")
        verdict = share_verdict(good, total)
        if len(have) < len(cases):
            return Outcome("; ".join(parts), "pending",
                           f"{len(have)} of {len(cases)} cases run; so far '{verdict}' "
                           "(R^2 >= 0.9 in every realisation)")
        return Outcome("; ".join(parts), verdict, "R^2 >= 0.9 in every realisation")
    return evaluate


@one_case
def calibrated(rs, model: str, paper_a1: float, paper_a2: float) -> Outcome:
    """The model (``"present"`` with a_3 = 1, or ``"combined"`` with k_1 = 1) calibrated
    on the case's D_f(t) as the paper calibrates it on Flo4: a_1 and a_2 each judged as
    "about" the paper's value (:func:`~coupler.reproduction.rules.approx_verdict`), the
    verdict the worse of the two."""
    cal = [calibrate(model_frames(r), paper_case(r.case), model,
                     **({"a3": 1.0} if model == "present" else {})) for r in rs]
    a1 = spread([c.coefficients["a1"] for c in cal], rs)
    a2 = spread([c.coefficients["a2"] for c in cal], rs)
    r2 = min(c.r_squared["D_f_mean"] for c in cal)
    verdict = worst_verdict([approx_verdict(a1, paper_a1), approx_verdict(a2, paper_a2)])
    out = _provisional(a1, verdict, f"calibrated on D_f(t) of the whole run (R^2 of D_f "
                                    f"{r2:.3f})")
    return Outcome(f"a_1 {a1}, a_2 {a2}", out.verdict, out.note)


@one_case
def a1_robustness(rs, a1_values=(2.0, 32.0)) -> Outcome:
    """The present model (a_3 = 1) calibrated on the case, then run with each of
    ``a1_values`` instead of the calibrated a_1: reproduced where its D_f(t) stays within
    25% of the calibrated prediction at every frame, partly within 50%, else not (the
    paper's "reasonably robust", fig:new_model_comparsion)."""
    worst = []
    for r in rs:
        frames, params = model_frames(r), paper_case(r.case)
        cal = calibrate(frames, params, "present", a3=1.0)
        a2 = cal.coefficients["a2"]
        ref = present_model(params, frames["time"], cal.coefficients["a1"], a2,
                            clip_to_compact=True).D_f
        worst.append(max(float(np.max(np.abs(present_model(
            params, frames["time"], a1, a2, clip_to_compact=True).D_f / ref - 1.0)))
            for a1 in a1_values))
    s = spread(worst, rs)
    verdict = "reproduced" if s.mean <= 0.25 else "partly" if s.mean <= 0.5 else "not"
    out = _provisional(s, verdict, f"a_1 = {', '.join(f'{a:g}' for a in a1_values)} against "
                                   "the calibrated a_1, the calibrated a_2 kept")
    return Outcome(f"largest change of D_f {s}", out.verdict, out.note)


def k2_differs(a: str, b: str):
    """One constant k_2 does not fit both cases (fig:typical_fitting_Df_nf): the k_2
    fitted to both cases' frames together leaves, in at least one of them, 1.5 times the
    misfit (sum of squared n_f residuals) of that case's own k_2 (reproduced), less than
    1.1 times in both (not), or in between (partly). n_f = 2 is then reached at
    D_f/D_p = 2^(1/k_2), which the value column gives."""
    def evaluate(data):
        missing = [c for c in (a, b) if not data.get(c)]
        if missing:
            return _pending_run(missing)
        pts = {}
        for c in (a, b):
            f = [model_frames(r) for r in data[c]]
            d = np.concatenate([x["D_f_mean"] / r.d_p for x, r in zip(f, data[c])])
            n = np.concatenate([x["n_f_mean"] for x in f])
            ok = np.isfinite(d) & np.isfinite(n)
            pts[c] = (d[ok], n[ok])
        common = fit_k2(np.concatenate([pts[a][0], pts[b][0]]),
                        np.concatenate([pts[a][1], pts[b][1]])).k2
        ratios, chars = [], []
        for c in (a, b):
            d, n = pts[c]
            own = fit_k2(d, n).k2
            ratios.append(np.sum((d ** common - n) ** 2) / np.sum((d ** own - n) ** 2))
            chars.append(spread([2.0 ** (1.0 / case_k2(r)) for r in data[c]], data[c]))
        verdict = ("reproduced" if max(ratios) >= 1.5 else
                   "not" if max(ratios) < 1.1 else "partly")
        return at_equilibrium([data[a], data[b]], Outcome(
            f"n_f = 2 at D_f/D_p {a} {chars[0]}, {b} {chars[1]}; one k_2 = {common:.3g} "
            f"raises the misfit {ratios[0]:.2f}x ({a}), {ratios[1]:.2f}x ({b})", verdict,
            "k_2 fitted to both cases' frames against each case's own"))
    return evaluate


def k2_law_refit(cases: list[str], law: str, paper_r2: float):
    """Refit the paper's law for k_2 across the cases at hand: ``law = "St_Co_G"``
    (eq:fitting_k2) or ``"char"`` (eq:fitting_k2_char), on each case's mean fitted k_2.
    Reproduced where our refit reaches R^2 >= the paper's minus 0.1 and its exponents
    have the paper's signs, partly where one of the two holds, not where neither does;
    pending until every case is in (the paper fits all 15)."""
    def evaluate(data):
        missing = [c for c in cases if not data.get(c)]
        have, k2, left_out = [], [], []
        for c in (c for c in cases if data.get(c)):
            try:
                k2.append(float(np.mean([case_k2(r) for r in data[c]])))
                have.append(c)
            except ValueError as err:      # too few flocs: no k_2 (the paper's Flo1 has one)
                left_out.append(f"{c} ({err})")
        params = [paper_case(c) for c in have]
        try:
            if law == "St_Co_G":
                fit = fit_k2_law([PARAM[c]["St"] for c in have], [PARAM[c]["Co"] for c in have],
                                 [PARAM[c]["G"] for c in have], k2)
                paper_signs = np.sign(K2_FIT_COEFFS[1:])
            else:
                fit = fit_k2_char_law([p.St_char for p in params], [p.Co_char for p in params],
                                      k2)
                paper_signs = np.sign(K2_CHAR_COEFFS[1:])
        except ValueError as err:          # too few cases, or a parameter that never varies
            return Outcome("-", "pending", f"{len(have)} of {len(cases)} cases with a k_2, "
                                           f"too few for the refit ({err})")
        signs = np.array_equal(np.sign(list(fit.exponents.values())), paper_signs)
        good = fit.r_squared >= paper_r2 - 0.1
        verdict = ("reproduced", "partly", "not")[2 - int(signs) - int(good)]
        ours = (f"prefactor {fit.prefactor:.3g}, exponents "
                + ", ".join(f"{k} {e:.3g}" for k, e in fit.exponents.items())
                + f", R^2 {fit.r_squared:.2f} ({fit.n_runs} cases)")
        note = "refit on each case's mean k_2" + (f"; left out: {', '.join(left_out)}"
                                                  if left_out else "")
        if missing:
            return Outcome(ours, "pending", f"not run yet: {', '.join(missing)}; so far "
                                            f"it would be '{verdict}' ({note})")
        return at_equilibrium([data[c] for c in have], Outcome(ours, verdict, note))
    return evaluate


def nf_deviation(r: Realisation, a3: float = 1.0) -> float:
    """The :data:`DEVIATION_QUANTILE` quantile over the run's flocced frames (mean D_f
    above :data:`FLOCCED` D_p) of |n_f(eq:fitting_nf) / n_f - 1|; ValueError where it has
    none (:func:`model_frames`)."""
    f, p = model_frames(r), paper_case(r.case)
    d = f["D_f_mean"] / r.d_p
    m = (d > FLOCCED) & np.isfinite(f["n_f_mean"])
    model = new_relation_nf(d[m], p.St_char, p.Co_char, a3)
    return float(np.quantile(np.abs(model / f["n_f_mean"][m] - 1.0), DEVIATION_QUANTILE))


def nf_relation_within(cases: list[str], tol: float = 0.3):
    """eq:fitting_nf with a_3 = 1 matches each case's n_f(D_f) within ``tol``
    (:func:`nf_deviation`): reproduced in every case, not in none, partly in some;
    pending until every case is in."""
    def evaluate(data):
        have = [c for c in cases if data.get(c)]
        if not have:
            return _pending_run(cases)
        devs, unfloc = {}, []
        for c in have:
            try:
                devs[c] = spread([nf_deviation(r) for r in data[c]], data[c])
            except ValueError:             # no flocs: eq:fitting_nf has nothing to match
                unfloc.append(c)
        ours = "; ".join([f"{c} {s}" for c, s in devs.items()]
                         + [f"{c} no flocs (mean D_f <= {FLOCCED:g} D_p)" for c in unfloc])
        if not devs:
            return Outcome(ours, "pending", "no case with flocs to match yet")
        hits = sum(s.mean <= tol for s in devs.values())
        verdict = "reproduced" if hits == len(devs) else "not" if hits == 0 else "partly"
        missing = [c for c in cases if c not in have]
        if missing:
            return Outcome(ours, "pending", f"{len(have)} of {len(cases)} cases run; so far "
                                            f"it would be '{verdict}'")
        return at_equilibrium([data[c] for c in have], Outcome(
            ours, verdict, f"{DEVIATION_QUANTILE:.0%} quantile of |n_f,model/n_f - 1| over the "
                           f"frames with D_f > {FLOCCED:g} D_p"))
    return evaluate
