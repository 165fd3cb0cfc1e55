"""How the paper's findings are judged: the statistics of one realisation, the verdict
rules, and the rule factories that :mod:`coupler.reproduction.claims` builds its findings
from (those of section 5 are in :mod:`coupler.reproduction.model_rules`).

Verdicts. ``reproduced``, ``partly``, ``not``, or ``pending`` (the case has not been run
at the campaign rung, or its N_f has not reached a plateau yet: the value shown is then
provisional, from the last third of the run). A value the paper gives as "about x" (read
off a figure of one realisation) is reproduced when ours lies within the larger of twice
the seed spread and 25% of x, partly within 50%, otherwise not. A trend across a sweep
is reproduced when the case means are ordered as the paper says and neighbours differ by
more than their combined spread, partly when ordered but within the spread, not when a
pair is reversed by more than the spread; a case of one realisation is given the relative
seed spread pooled over the cases with several.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..analysis.stages import slope_with_error
from ..fluid.averaging import window_average
from ..models.paper_cases import FLOCCULATION
from .results import Realisation, Spread, spread

VERDICTS = ("reproduced", "partly", "not", "pending")
SWEEPS = {"cohesion": ["Flo1", "Flo2", "Flo3", "Flo4", "Flo5"],
          "shear rate": ["Flo6", "Flo7", "Flo8", "Flo9"],
          "Stokes": ["Flo10", "Flo11", "Flo12", "Flo13"],
          "Flo14, Flo15": ["Flo14", "Flo15"]}
#: The paper's parameters of each case (tab:flocculation cases).
PARAM = {name: {"rho_s": v[2], "St": v[3], "Co": v[4], "G": v[5]}
         for name, v in FLOCCULATION.items()}
RELATIVE_TOL, PARTLY_TOL = 0.25, 0.5


@dataclass(frozen=True)
class Outcome:
    """Our value (text, with seed spread), the verdict, and a note on how it was judged."""

    ours: str
    verdict: str
    note: str = ""


# ---- statistics of one realisation --------------------------------------------------------
def t_eq(r: Realisation) -> float:
    return float(r.summary["stage"]["t_eq"])


def n_f_eq(r: Realisation) -> float:
    return float(r.summary["stage"]["N_f_eq"])


def window_mean(column: str) -> Callable[[Realisation], float]:
    return lambda r: r.frames_mean(column)


def over_eta(column: str) -> Callable[[Realisation], float]:
    return lambda r: r.frames_mean(column) / r.eta


def transitions_mean(column: str) -> Callable[[Realisation], float]:
    return lambda r: r.transitions_mean(column)


def big_growth_mean(r: Realisation) -> float:
    """Mean Delta t_big,gro (T0): how long the big flocs whose episodes start in the
    equilibrium window kept growing (those still growing at the run's end left out)."""
    g = r.big_growth
    if not g or "growth" not in g or g["growth"].size == 0:
        return float("nan")
    m = r.in_window(g["start"]) & (g["growth_censored"] == 0)
    return float(g["growth"][m].mean()) if m.any() else float("nan")


def big_whole_mean(r: Realisation) -> float:
    """Mean time (T0) the big flocs whose episodes start in the equilibrium window stayed
    big and whole (episodes cut by the run's end left out)."""
    g = r.big_growth
    if not g or g["duration"].size == 0:
        return float("nan")
    m = r.in_window(g["start"]) & (g["censored"] == 0)
    return float(g["duration"][m].mean()) if m.any() else float("nan")


def size_decay(r: Realisation) -> tuple[float, float, bool]:
    """The equilibrium size distribution: decay rate of ln(pdf) per unit D_f/D_p (least
    squares over the occupied bins), its R^2, and whether the smallest bin holds the peak."""
    s = r.sizes
    if not s or s["count"].size < 3:
        return float("nan"), float("nan"), False
    ok = s["count"] > 0
    x = 0.5 * (s["Df_over_Dp_lo"] + s["Df_over_Dp_hi"])[ok]
    y = np.log(s["pdf"][ok])
    slope, icpt = np.polyfit(x, y, 1)
    res = y - (slope * x + icpt)
    r2 = 1.0 - res @ res / np.sum((y - y.mean()) ** 2)
    return float(-slope), float(r2), bool(np.argmax(s["pdf"]) == 0)


def mean_abs_cos(r: Realisation, size_class: str, pair: str) -> tuple[float, int]:
    """Mean |cos| of an alignment pair in a size class (uniform directions: 0.5) and the
    number of samples of the class."""
    a = r.alignment
    if not a:
        return float("nan"), 0
    m = (a["size_class"] == size_class) & (a["pair"] == pair)
    if not m.any():
        return float("nan"), 0
    lo, hi, pdf = a["abs_cos_lo"][m], a["abs_cos_hi"][m], a["pdf"][m]
    n = int(a["samples"][m][0])
    total = np.sum(pdf * (hi - lo))
    return (float(np.sum(pdf * (hi - lo) * 0.5 * (lo + hi)) / total) if total > 0
            else float("nan")), n


# ---- judging ---------------------------------------------------------------------------------
def _pending_run(cases) -> Outcome:
    return Outcome("-", "pending", f"not run yet ({', '.join(cases)})")


def _provisional(s: Spread, verdict: str, note: str = "") -> Outcome:
    if s.final:
        return Outcome(str(s), verdict, note)
    return Outcome(str(s), "pending",
                   "no plateau yet; provisional value (last third of the run)"
                   + (f"; it would be '{verdict}'" if verdict != "pending" else "")
                   + (f"; {note}" if note else ""))


def at_equilibrium(rss, out: Outcome) -> Outcome:
    """``out`` as it is where every realisation of ``rss`` (lists of realisations) has
    reached its plateau, else pending with what it would be (fits over a whole run change
    while the run goes on)."""
    if all(r.reached for rs in rss for r in rs) or out.verdict == "pending":
        return out
    return Outcome(out.ours, "pending", f"no plateau yet in some cases; so far it would be "
                                        f"'{out.verdict}' ({out.note})")


def share_verdict(hits: int, total: int) -> str:
    """Reproduced when every realisation shows it, not when none does, else partly."""
    return "reproduced" if hits == total else ("not" if hits == 0 else "partly")


def worst_verdict(verdicts) -> str:
    """The least favourable of several verdicts (pending the least of all)."""
    return max(verdicts, key=VERDICTS.index)


def approx_verdict(s: Spread, paper: float) -> str:
    """Reproduced within max(2 sd, 25%), partly within 50%, else not (module docstring)."""
    if s.n == 0 or not np.isfinite(s.mean):
        return "pending"
    d = abs(s.mean - paper)
    if d <= max(2.0 * s.sd, RELATIVE_TOL * abs(paper)):
        return "reproduced"
    return "partly" if d <= PARTLY_TOL * abs(paper) else "not"


def one_case(rule: Callable[..., Outcome]):
    """A rule judged on one case's realisations, ``rule(rs, *args)``, as the factory
    ``rule(case, *args)`` of its ``evaluate(data)``: pending while the case is not in the
    results."""
    @functools.wraps(rule)
    def factory(case: str, *args):
        def evaluate(data):
            rs = data.get(case)
            return rule(rs, *args) if rs else _pending_run([case])
        return evaluate
    return factory


@one_case
def approx(rs, stat, paper: float) -> Outcome:
    """"About ``paper``" in the case (:func:`one_case`)."""
    s = spread([stat(r) for r in rs], rs)
    return _provisional(s, approx_verdict(s, paper))


@one_case
def condition(rs, stat, test: Callable[[float], bool], rule: str) -> Outcome:
    """A bound or inequality on one statistic of the case: reproduced when every
    realisation satisfies ``test``, not when none does, partly otherwise."""
    values = [stat(r) for r in rs]
    s = spread(values, rs)
    hits = sum(bool(test(v)) for v in values if np.isfinite(v))
    verdict = share_verdict(hits, s.n)
    return _provisional(s, verdict, rule)


def pooled_relative_sd(data: dict, stat) -> float:
    """The seed spread of ``stat`` relative to its mean, pooled over the cases of ``data``
    with several realisations: sqrt(sum (n - 1) (sd / mean)^2 / sum (n - 1)); NaN where
    none has several."""
    spreads = [spread([stat(r) for r in rs], rs) for rs in data.values()]
    dof = np.array([s.n - 1 for s in spreads if s.n > 1 and s.mean], float)
    rel = np.array([s.sd / s.mean for s in spreads if s.n > 1 and s.mean], float)
    return float(np.sqrt(np.sum(dof * rel ** 2) / dof.sum())) if dof.size else float("nan")


def order_verdict(spreads: list[Spread], sign: int, relative_sd: float = float("nan")) -> str:
    """Verdict on ``spreads`` that should rise (``sign`` +1) or fall (-1) in the order
    given: reproduced when every neighbouring pair differs that way by more than their
    combined spread, not when a pair is reversed by more than it, else partly. A case of
    one realisation has no spread of its own: it is given ``relative_sd`` times its mean
    (:func:`pooled_relative_sd` over the cases with several); where that is NaN, its pairs
    are neither resolved nor reversed, so the verdict is at most partly."""
    def sd(s: Spread) -> float:
        return s.sd if s.n > 1 else relative_sd * abs(s.mean)

    ordered, resolved, reversed_ = True, True, False
    for a, b in zip(spreads, spreads[1:]):
        diff = sign * (b.mean - a.mean)
        tol = np.hypot(sd(a), sd(b))     # NaN (no comparison holds) where unknown
        ordered &= diff > 0
        resolved &= diff > tol
        reversed_ |= diff < -tol
    return "not" if reversed_ else "reproduced" if ordered and resolved else "partly"


def trend(cases: list[str], param: str | None, stat, sign: int, label: str = ""):
    """``stat`` grows with the case parameter ``param`` (``sign`` +1) or falls (-1)
    across ``cases``, or along ``cases`` as listed where ``param`` is None (module
    docstring for the verdict)."""
    def evaluate(data):
        have = [c for c in cases if data.get(c)]
        if len(have) < 2:
            return _pending_run([c for c in cases if c not in have] or cases)
        if param is not None:
            have.sort(key=lambda c: PARAM[c][param])
        spreads = [spread([stat(r) for r in data[c]], data[c]) for c in have]
        relative_sd = pooled_relative_sd(data, stat)
        verdict = order_verdict(spreads, sign, relative_sd)
        ours = "; ".join(f"{c} {s}" for c, s in zip(have, spreads))
        if any(s.n == 1 for s in spreads):
            ours += "; " + _borrowed_spread(relative_sd)
        final = all(s.final for s in spreads)
        missing = [c for c in cases if c not in have]
        if not final or missing:
            why = []
            if missing:
                why.append(f"not run yet: {', '.join(missing)}")
            if not final:
                why.append("no plateau yet in some cases")
            return Outcome(ours, "pending", "; ".join(why) + f"; so far it would be '{verdict}'")
        return Outcome(ours, verdict, label)
    return evaluate


def _borrowed_spread(relative_sd: float) -> str:
    """What a case of one realisation is given for its seed spread (:func:`order_verdict`)."""
    if np.isfinite(relative_sd):
        return (f"one-seed cases given the pooled seed spread, {100 * relative_sd:.2g}% of "
                f"the mean")
    return "seed spread unknown: no case has several realisations"


def needs(cases: list[str], evaluate: Callable[[dict], Outcome]) -> Callable[[dict], Outcome]:
    """``evaluate`` (judged on the cases at hand), pending until every one of ``cases``
    is in the results."""
    def wrapped(data):
        out = evaluate(data)
        missing = [c for c in cases if not data.get(c)]
        if not missing:
            return out
        if out.verdict == "pending":
            return Outcome(out.ours, "pending", f"{out.note}; not run yet: {', '.join(missing)}")
        return Outcome(out.ours, "pending", f"not run yet: {', '.join(missing)}; so far "
                                            f"'{out.verdict}' ({out.note})")
    return wrapped


def guarded(evaluate: Callable[[dict], Outcome]) -> Callable[[dict], Outcome]:
    """``evaluate``, pending with the fit's message where a fit fails (a case whose
    particles never flocculate has no k_2, no growth curve)."""
    @functools.wraps(evaluate)
    def wrapped(data):
        try:
            return evaluate(data)
        except (ValueError, RuntimeError) as err:
            return Outcome("-", "pending", f"no fit: {err}")
    return wrapped


NOT_JUDGED = "not judged: "


def not_judged(reason: str) -> Callable[[dict], Outcome]:
    """A finding no statistic of ours tests (an anecdote, an interpretation): pending for
    good, its note ``NOT_JUDGED + reason``."""
    return lambda data: Outcome("-", "pending", NOT_JUDGED + reason)


@one_case
def plateau(rs) -> Outcome:
    """N_f falls from N and levels off at N_f,eq."""
    s_n, s_t = spread([n_f_eq(r) for r in rs], rs), spread([t_eq(r) for r in rs], rs)
    reached = sum(r.reached for r in rs)
    ours = f"N_f,eq {s_n}, t_eq {s_t}; plateau in {reached} of {len(rs)}"
    if reached == len(rs):
        return Outcome(ours, "reproduced")
    drifts = ", ".join(f"{100 * r.summary['stage']['drift']:.1f}%" for r in rs)
    return Outcome(ours, "pending", f"N_f still drifts across the last third ({drifts}) "
                                    f"at t = {min(r.t_end for r in rs):.0f}")


@one_case
def rise_and_fall(rs) -> Outcome:
    """The counts of flocs with N_p = 2 and 3 peak, then decline."""
    notes, ok = [], 0
    for r in rs:
        t = r.frames["time"]
        good = True
        for col in ("N_f_2", "N_f_3"):
            k = int(np.argmax(r.frames[col]))
            good &= 0 < k < t.size - 1 and r.frames[col][-1] < 0.7 * r.frames[col][k]
            notes.append(f"{col[4:]}: peak {r.frames[col][k]:.0f} at t = {t[k]:.0f}, "
                         f"last {r.frames[col][-1]:.0f}")
        ok += good
    verdict = share_verdict(ok, len(rs))
    return Outcome(notes[0] + "; " + notes[1] + f" ({rs[0].name})", verdict,
                   f"{ok} of {len(rs)} realisations peak and fall below 70% of the peak")


@one_case
def ad_vs_br(rs) -> Outcome:
    """theta_ad differs from theta_br in the equilibrium stage."""
    diffs, sig = [], 0
    for r in rs:
        tr = r.transitions
        mean, err, _ = window_average(tr["t_start"], tr["theta_ad"] - tr["theta_br"],
                                      *r.window)
        diffs.append(mean)
        sig += abs(mean) > 2.0 * err
    s = spread(diffs, rs)
    verdict = share_verdict(sig, len(rs))
    return _provisional(s, verdict, "theta_ad - theta_br; significant when beyond 2 "
                                    "standard errors of the window mean (for correlated "
                                    "intervals)")


def psd_shape(cases: list[str]):
    """Peak in the smallest bin, exponential decay in D_f."""
    def evaluate(data):
        have = [c for c in cases if data.get(c)]
        if not have:
            return _pending_run(cases)
        parts, good, total, final = [], 0, 0, True
        for c in have:
            rates = [size_decay(r) for r in data[c]]
            total += len(rates)
            good += sum(peak and r2 >= 0.9 for _, r2, peak in rates)
            final &= all(r.reached for r in data[c])
            parts.append(f"{c}: decay {spread([x[0] for x in rates], data[c])} per D_p, "
                         f"R^2 {min(x[1] for x in rates):.2f}-{max(x[1] for x in rates):.2f}, "
                         f"peak in the first bin in {sum(x[2] for x in rates)} of {len(rates)}")
        verdict = share_verdict(good, total)
        if len(have) < len(cases) or not final:
            why = "not all cases run" if len(have) < len(cases) else "no plateau yet"
            return Outcome("; ".join(parts), "pending", f"{why}; so far '{verdict}'")
        return Outcome("; ".join(parts), verdict, "peak in the first bin and ln(pdf) linear "
                                                  "in D_f/D_p with R^2 >= 0.9")
    return evaluate


@one_case
def alignment(rs, size_class: str, pair: str, aligned: bool) -> Outcome:
    """Mean |cos| of an alignment pair in a size class: aligned when above 0.6, no
    preference between 0.4 and 0.6 (uniform directions give 0.5)."""
    vals = [mean_abs_cos(r, size_class, pair) for r in rs]
    n = sum(v[1] for v in vals)
    if n == 0:
        return Outcome("no flocs in the class", "not",
                       "every elongated floc of two or more spheres has D_f >= 2 D_p, "
                       "which is 0.89 eta in Flo9: the class is empty by definition")
    s = spread([v[0] for v in vals], rs)
    hit = s.mean > 0.6 if aligned else 0.4 <= s.mean <= 0.6
    verdict = "reproduced" if hit else "not"
    return Outcome(f"mean |cos| {s}, {n} samples", verdict,
                   "pooled over the whole run, as in the paper")


@one_case
def co_rise(rs) -> Outcome:
    """D_f and n_f rise together (their correlation over the frames at least 0.8)."""
    corr = []
    for r in rs:
        d, n = r.frames["D_f_mean"], r.frames["n_f_mean"]
        # no floc at all (constant series): no correlation to speak of
        corr.append(float(np.corrcoef(d, n)[0, 1]) if d.std() > 0 and n.std() > 0
                    else float("nan"))
    s = spread(corr, rs)
    return Outcome(f"correlation {s}", share_verdict(sum(c >= 0.8 for c in corr), len(rs))
                   if s.n else "pending",
                   f"correlation of mean D_f and mean n_f over the run, {rs[0].case}")


def gro_shr_ratio(r: Realisation, among: str = "") -> float:
    """theta_id,gro / theta_id,shr over the window; ``among="_np2"``: over the flocs of two
    or more particles only (the transitions' ``theta_id_*_np2`` columns)."""
    return r.transitions_mean("theta_id_gro" + among) / r.transitions_mean("theta_id_shr" + among)


def gro_over_shr(cases: list[str]):
    """theta_id,gro much larger than theta_id,shr (ratio at least 3)."""
    def evaluate(data):
        have = [c for c in cases if data.get(c)]
        if not have:
            return _pending_run(cases)
        c = have[0]
        rs = data[c]
        s = spread([gro_shr_ratio(r) for r in rs], rs)
        verdict = "reproduced" if s.mean >= 3 else ("partly" if s.mean > 1 else "not")
        out = _provisional(s, verdict, f"ratio theta_id,gro / theta_id,shr in {c} (single "
                                       "particles that stay single count as gro, as the "
                                       "paper defines it)")
        return out
    return evaluate


def shape_change_balance(case: str):
    """Stretching against compaction among the flocs that can change shape: theta_id,gro /
    theta_id,shr over flocs of two or more particles (``theta_id_gro_np2`` over
    ``theta_id_shr_np2``). The paper reads a ratio much larger than 1 as flocs being
    stretched until they break; at least 3 (as for `gro_over_shr`) is reproduced, at
    least 1.5 partly, below that stretching and compaction nearly balance: not."""
    def evaluate(data):
        rs = data.get(case)
        if not rs:
            return _pending_run([case])
        have = [r for r in rs if "theta_id_gro_np2" in r.transitions]
        if not have:
            return Outcome("-", "pending", f"{case}'s results were collected before the "
                                           "split by N_p; collect its runs again")
        s = spread([gro_shr_ratio(r, "_np2") for r in have], have)
        verdict = "reproduced" if s.mean >= 3 else ("partly" if s.mean >= 1.5 else "not")
        everything = spread([gro_shr_ratio(r) for r in have], have)
        return _provisional(s, verdict, "ratio theta_id,gro / theta_id,shr over the flocs "
                                        f"of N_p >= 2 in {case} (over all flocs {everything})")
    return evaluate


@one_case
def no_plateau_by(rs, t_paper: float) -> Outcome:
    """N_f has not levelled off by ``t_paper`` (T0): not where every realisation reaches
    its plateau before then, partly where some do, reproduced where none has by then and
    the runs went that far, pending while they stop earlier without a plateau."""
    early = [r for r in rs if r.reached and t_eq(r) < t_paper]
    t_end = min(r.t_end for r in rs)
    ours = (f"plateau in {len(early)} of {len(rs)} by t = {min(t_end, t_paper):.0f}"
            + (f" (t_eq {spread([t_eq(r) for r in early], early)})" if early else ""))
    if early:
        return Outcome(ours, "not" if len(early) == len(rs) else "partly")
    if t_end >= t_paper:
        return Outcome(ours, "reproduced")
    return Outcome(ours, "pending", f"no plateau yet at t = {t_end:.0f}; the paper's "
                                    f"statement is about t = {t_paper:.0f}")


def transient_window_end(rss: list[list[Realisation]]) -> float:
    """End (T0) of the transient common to several cases' realisations: the earliest
    onset of equilibrium, or the earliest end of a run without a plateau."""
    return min(t_eq(r) if r.reached else r.t_end for rs in rss for r in rs)


def transient_mean(column: str, t_end: float) -> Callable[[Realisation], float]:
    """The mean of a frames column over the transient, insertion to ``t_end`` (T0)."""
    def stat(r: Realisation) -> float:
        m = r.frames["time"] <= t_end
        return float(np.nanmean(r.frames[column][m])) if m.any() else float("nan")
    return stat


def transient_inversion(a: str, b: str):
    """Over their common transient, case ``a`` has larger flocs (D_f) than ``b`` with
    fewer particles (N_p) and a lower fractal dimension (n_f). Each inequality is judged
    as a trend of two cases (:func:`order_verdict`); the verdict is the worst of the three."""
    def evaluate(data):
        missing = [c for c in (a, b) if not data.get(c)]
        if missing:
            return _pending_run(missing)
        t_end = transient_window_end([data[a], data[b]])
        parts, verdicts = [], []
        for column, sign, label in (("D_f_mean", -1, "D_f"), ("N_p_mean", +1, "N_p"),
                                    ("n_f_mean", +1, "n_f")):
            stat = transient_mean(column, t_end)
            s = [spread([stat(r) for r in data[c]], data[c]) for c in (a, b)]
            relative_sd = pooled_relative_sd(data, stat)
            verdicts.append(order_verdict(s, sign, relative_sd))
            parts.append(f"{label} {a} {s[0]}, {b} {s[1]}")
            if s[0].n == 1 or s[1].n == 1:
                parts[-1] += f" ({_borrowed_spread(relative_sd)})"
        return Outcome("; ".join(parts), worst_verdict(verdicts),
                       f"means over the transient, t <= {t_end:.0f} (the earlier onset of "
                       f"equilibrium or end of run)")
    return evaluate


def growth_rate(r: Realisation, t) -> np.ndarray:
    """dD_f/dt (L0/T0) of the eq:fitting_Df fit, D_f = b_1 (e^{b_2 (t - t_0)} - 1) + D_p
    (t_0: its first frame), at ``t`` (T0): b_1 b_2 e^{b_2 (t - t_0)}; NaN where the fit
    failed (:func:`coupler.analysis.stages.fit_early_growth`)."""
    fit = r.summary.get("fit", {})
    b1, b2 = float(fit.get("b1", np.nan)), float(fit.get("b2", np.nan))
    return b1 * b2 * np.exp(b2 * (np.asarray(t, float) - float(fit.get("t0", 0.0))))


def mean_growth_rate(rs: list[Realisation], t) -> np.ndarray:
    """The realisations' mean of :func:`growth_rate` at ``t``."""
    return np.mean([growth_rate(r, t) for r in rs], axis=0)


def first_crossing(t, faster, slower) -> float:
    """The first time in ``t`` at which the rate ``faster`` (ahead at ``t[0]``) falls below
    ``slower``; NaN if it never does."""
    behind = np.nonzero(np.asarray(faster) < np.asarray(slower))[0]
    return float(t[behind[0]]) if behind.size else float("nan")


def growth_rate_rule(cases: list[str], param: str, judge):
    """A finding on the growth-rate curves of a sweep (fig:Df_speed_t_varying_G and _St):
    the cases at hand ordered by ``param``, the seeds' mean rate of their eq:fitting_Df
    fits on a grid ``t`` (T0) over the longest run, and ``judge(have, t, rates)``, which
    returns our value, the verdict and a note; pending while a case is missing, a fit
    failed or a realisation has no plateau yet (its fit runs to the plateau's onset, which
    moves while the run goes on)."""
    def evaluate(data):
        have = sorted((c for c in cases if data.get(c)), key=lambda c: PARAM[c][param])
        if len(have) < 2:
            return _pending_run([c for c in cases if c not in have] or cases)
        t = np.linspace(0.0, max(r.t_end for c in have for r in data[c]), 20001)
        rates = {c: mean_growth_rate(data[c], t) for c in have}
        if not all(np.all(np.isfinite(v)) for v in rates.values()):
            return Outcome("-", "pending", "an eq:fitting_Df fit failed")
        ours, verdict, note = judge(have, t, rates)
        missing = [c for c in cases if c not in have]
        if missing:
            return Outcome(ours, "pending", f"not run yet: {', '.join(missing)}; so far "
                                            f"it would be '{verdict}'")
        return at_equilibrium([data[c] for c in have], Outcome(ours, verdict, note))
    return evaluate


def _initial_rates(have, rates) -> str:
    return f"initial dD_f/dt {', '.join(f'{c} {rates[c][0]:.3g}' for c in have)}"


def rate_crossover(cases: list[str], t_paper: float):
    """The paper's fig:Df_speed_t_varying_G: at first the floc growth rate dD_f/dt (of the
    eq:fitting_Df fits) rises with G; later the order reverses. Reproduced where it rises
    with G at t = 0 and every neighbouring pair's rates cross within a factor 2 of
    ``t_paper`` (T0), partly where they cross elsewhere, not where the early order or a
    crossing is missing."""
    def judge(have, t, rates):
        early = all(rates[hi][0] > rates[lo][0] for lo, hi in zip(have, have[1:]))
        cross = [first_crossing(t, rates[hi], rates[lo]) for lo, hi in zip(have, have[1:])]
        if not early or not np.all(np.isfinite(cross)):
            verdict = "not"
        else:
            near = all(0.5 * t_paper <= x <= 2.0 * t_paper for x in cross)
            verdict = "reproduced" if near else "partly"
        return (f"{_initial_rates(have, rates)}; crossings at t = "
                f"{', '.join(f'{x:.3g}' for x in cross)}", verdict,
                "rates of the eq:fitting_Df fits, G rising left to right; crossings of "
                "neighbouring cases")
    return growth_rate_rule(cases, "G", judge)


def stokes_rate(cases: list[str], t_paper: float):
    """The paper's fig:Df_speed_t_varying_St: at first the case with St of O(1) (the one
    nearest 1 in log St) grows fastest, and that changes after ``t_paper`` (T0).
    Reproduced where it is fastest at t = 0 and another case overtakes it after
    ``t_paper``, partly where one of the two holds, not where neither does."""
    def judge(have, t, rates):
        order_one = min(have, key=lambda c: abs(np.log(PARAM[c]["St"])))
        first = max(have, key=lambda c: rates[c][0])
        others = np.max([rates[c] for c in have if c != first], axis=0)
        overtaken = first_crossing(t, rates[first], others)
        hits = (first == order_one) + (np.isfinite(overtaken) and overtaken > t_paper)
        return (f"{_initial_rates(have, rates)}; {first} fastest until t = {overtaken:.3g}",
                ("reproduced", "partly", "not")[2 - int(hits)],
                f"rates of the eq:fitting_Df fits; St of O(1): {order_one}")
    return growth_rate_rule(cases, "St", judge)


#: The floc counts by particle number of frames.csv (N_p = 1, 2, 3, more).
NP_CLASSES = ("N_f_1", "N_f_2", "N_f_3", "N_f_gt3")


def np_distribution_rate(r: Realisation, t0: float, t1: float) -> tuple[float, bool]:
    """How fast the N_p distribution changes over ``t0 <= t <= t1`` (T0): the summed
    |trend| per T0 of the shares N_f,k / N_f of the classes :data:`NP_CLASSES`, and
    whether some share's trend exceeds twice its error (for correlated frames,
    :func:`coupler.analysis.stages.slope_with_error`)."""
    f = r.frames
    m = (f["time"] >= t0) & (f["time"] <= t1)
    if m.sum() < 4:
        return float("nan"), False
    rate, changing = 0.0, False
    for column in NP_CLASSES:
        slope, err = slope_with_error(f["time"][m], f[column][m] / f["N_f"][m])
        rate += abs(slope)
        changing |= abs(slope) > 2.0 * err
    return rate, changing


@one_case
def still_changing_slowly(rs, part: float = 0.1, slow: float = 0.25) -> Outcome:
    """Toward the end of the flocculation stage (its last ``part``, up to t_eq) the N_p
    distribution still changes (a share's trend beyond twice its error) but slowly (at
    less than ``slow`` times its rate over the stage's first ``part``,
    :func:`np_distribution_rate`). Reproduced in every realisation, not in none, else
    partly."""
    ratios, hits = [], 0
    for r in rs:
        te = t_eq(r)
        early, _ = np_distribution_rate(r, 0.0, part * te)
        late, changing = np_distribution_rate(r, (1.0 - part) * te, te)
        ratios.append(late / early if early > 0 else float("nan"))
        hits += bool(changing and late < slow * early)
    s = spread(ratios, rs)
    out = _provisional(s, share_verdict(hits, len(rs)),
                       f"changing and below {slow:g} of the early rate in {hits} of {len(rs)}")
    return Outcome(f"late / early rate of change {s}", out.verdict, out.note)
