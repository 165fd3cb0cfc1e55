"""Calibrating the models against simulation output (``frames.csv`` of ``coupler analyse``).

* :func:`fit_k2` -- the exponent of ``n_f = (D_f/D_p)^k_2`` (eq:power_nf_Df, ``k_1 = 1``).
* :func:`fit_growth` -- ``N_p,eq`` and ``b`` of eq:Our new model Np,local from ``N_p(t)``.
* :func:`calibrate` -- ``a_1, a_2`` (and ``a_3`` of eq:fitting_nf) of the present or the
  combined model, either from the floc size ``D_f(t)`` as in the paper or from ``N_p(t)``.
* :func:`fit_k2_law`, :func:`fit_k2_char_law` -- refit the coefficients of eq:fitting_k2
  and eq:fitting_k2_char across several runs.

All fits are least squares in the plotted variable (``n_f``, ``N_p``, ``D_f``, ``k_2``),
and ``R^2 = 1 - SS_res/SS_tot`` is evaluated in that same variable. For the ``k_2`` laws
this linear-space ``R^2`` is the convention that reproduces the paper's 0.86 for
eq:fitting_k2_char (see docs/models.md); the log-space value is reported as well.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from .fractal import KHELIFA_DF_CHAR_OVER_DP, KHELIFA_NF_CHAR, k2_from_characteristic, khelifa_k2
from .parameters import FlocParameters
from .variable_nf import combined_model, present_model
from .zhao2020 import equilibrium_np_uncapped, growth_rate

MODELS = ("present", "combined")
TARGETS = ("Df", "Np")


def r_squared(observed, predicted) -> float:
    """Coefficient of determination ``1 - sum((o-p)^2) / sum((o-mean(o))^2)`` [-]."""
    observed, predicted = np.asarray(observed, float), np.asarray(predicted, float)
    ss_tot = np.sum((observed - observed.mean()) ** 2)
    ss_res = np.sum((observed - predicted) ** 2)
    return float(1.0 - ss_res / ss_tot) if ss_tot > 0.0 else float("nan")


@dataclass(frozen=True)
class PowerLawFit:
    """``n_f = k_1 (D_f/D_p)^k_2`` fitted to ``n_points`` frames; ``r_squared`` in ``n_f``."""

    k2: float
    k1: float
    r_squared: float
    n_points: int


def fit_k2(D_f_over_D_p, n_f, k1: float = 1.0) -> PowerLawFit:
    """Least-squares ``k_2`` [-] of eq:power_nf_Df with fixed ``k_1`` (1: single particles have ``n_f = 1``).

    Rows with NaN are dropped. Raises ValueError when no frame has ``D_f/D_p > 1``.
    """
    d, n = np.asarray(D_f_over_D_p, float), np.asarray(n_f, float)
    if d.shape != n.shape:
        raise ValueError(f"D_f/D_p and n_f differ in length ({d.size} vs {n.size})")
    ok = np.isfinite(d) & np.isfinite(n)
    d, n = d[ok], n[ok]
    if np.any(d < 1.0):
        raise ValueError("D_f/D_p below 1 in the data: is D_f in the same units as D_p?")
    informative = (d > 1.0) & (n > 0.0)
    if not informative.any():
        raise ValueError("no frame with D_f > D_p: k2 is undetermined (flocs never formed)")
    log_d = np.log(d[informative])
    k2_0 = float(np.sum(log_d * np.log(n[informative] / k1)) / np.sum(log_d ** 2))
    sol = least_squares(lambda p: k1 * d ** p[0] - n, x0=[k2_0])
    k2 = float(sol.x[0])
    return PowerLawFit(k2, k1, r_squared(n, k1 * d ** k2), int(d.size))


@dataclass(frozen=True)
class GrowthFit:
    """``N_p,eq`` [-] and ``b`` [1/T0] of eq:Our new model Np,local; ``r_squared`` in ``N_p``."""

    N_p_eq: float
    b: float
    r_squared: float
    n_points: int


def _np_curve(t, N_p_in, N_p_eq, b):
    # eq:Our new model Np,local
    return 1.0 / ((1.0 / N_p_in - 1.0 / N_p_eq) * np.exp(b * t) + 1.0 / N_p_eq)


def fit_growth(t, N_p, N_p_in: float = 1.0) -> GrowthFit:
    """Fit ``N_p,eq`` and ``b`` of eq:Our new model Np,local to mean particles per floc ``N_p(t)``.

    ``t`` [T0] from particle release, ``N_p`` [-]; ``N_p,in`` [-] is held fixed.
    Raises ValueError if ``N_p`` never rises above ``N_p,in`` (no flocculation to fit).
    """
    t, N_p = np.asarray(t, float), np.asarray(N_p, float)
    ok = np.isfinite(t) & np.isfinite(N_p)
    t, N_p = t[ok], N_p[ok]
    if np.any(t < 0.0):
        raise ValueError("times must be >= 0 (shift them so that particles are released at t = 0)")
    tail = N_p[t >= t.min() + 0.8 * np.ptp(t)]
    N_eq_0 = float(np.mean(tail))
    if not N_eq_0 > N_p_in * 1.001:
        raise ValueError(f"N_p stays at N_p,in = {N_p_in:g}: no flocculation to fit")
    # Start b from the linearised curve: ln((1/N_p - 1/N_eq)/(1/N_in - 1/N_eq)) = b t.
    ratio = (1.0 / N_p - 1.0 / N_eq_0) / (1.0 / N_p_in - 1.0 / N_eq_0)
    use = (ratio > 0.05) & (ratio < 0.95) & (t > 0.0)
    b_0 = (float(np.sum(t[use] * np.log(ratio[use])) / np.sum(t[use] ** 2)) if use.sum() >= 2
           else -3.0 / max(np.ptp(t), 1e-300))
    b_0 = min(b_0, -1e-12)

    def residual(p):
        return _np_curve(t, N_p_in, N_p_in + np.exp(p[0]), -np.exp(p[1])) - N_p

    sol = least_squares(residual, x0=[np.log(N_eq_0 - N_p_in), np.log(-b_0)])
    N_eq, b = N_p_in + float(np.exp(sol.x[0])), -float(np.exp(sol.x[1]))
    return GrowthFit(N_eq, b, r_squared(N_p, _np_curve(t, N_p_in, N_eq, b)), int(t.size))


@dataclass(frozen=True)
class Calibration:
    """Calibrated coefficients of one model and how well it then reproduces the data.

    ``coefficients``: ``a1``, ``a2`` and ``a3`` (present) or ``k1`` (combined). ``k2`` [-]
    is the exponent the model then uses. ``r_squared``: per data column (``D_f_mean``,
    ``n_f``, ``N_p_mean``) of the calibrated model. ``k2_fit`` and ``growth_fit`` are the
    direct fits of the data behind the calibration.
    """

    model: str
    target: str
    coefficients: dict
    k2: float
    r_squared: dict
    k2_fit: PowerLawFit
    growth_fit: GrowthFit
    notes: list = field(default_factory=list)


def _run_model(model, params, t, a1, a2, fixed, clip=False):
    if model == "present":
        return present_model(params, t, a1, a2, fixed["a3"], clip_to_compact=clip)
    return combined_model(params, t, a1, a2, fixed["k1"], fixed["n_f_char"],
                          fixed["D_f_char_over_D_p"], clip_to_compact=clip)


def calibrate(frames: dict, params: FlocParameters, model: str = "present", target: str = "Df",
              nf_column: str = "n_f_mean", a3: float | None = None, k1: float = 1.0,
              n_f_char: float = KHELIFA_NF_CHAR,
              D_f_char_over_D_p: float = KHELIFA_DF_CHAR_OVER_DP) -> Calibration:
    """Calibrate the present or the combined model on one run's frames.

    ``frames``: columns ``time`` [T0 from particle release], ``N_p_mean``, ``D_f_mean``
    [L0] and ``nf_column`` (see :func:`coupler.models.frames_io.read_frames`). ``params``:
    the run's parameters (``D_p``, ``N``, ``N_p,in`` ... as used by the model).

    1. ``k_2`` is fitted to ``(D_f/D_p, n_f)`` (:func:`fit_k2`); for the present model
       ``a_3 = k_2,fit / k_2(eq:fitting_k2_char)`` unless ``a3`` is given.
    2. ``N_p,eq`` and ``b`` are fitted to ``N_p(t)``, which gives ``a_1`` and ``a_2``
       by dividing by eq:Our new model Np,local,max and eq:Our new model b at 1.
    3. ``target = "Df"`` (the paper's choice) refines ``a_1, a_2`` by least squares of the
       model's ``D_f(t)`` against ``D_f_mean``; ``"Np"`` keeps step 2 (then ``a_1, a_2``
       are the same for both models, since ``N_p(t)`` does not involve ``n_f``).
    """
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")
    if target not in TARGETS:
        raise ValueError(f"target must be one of {TARGETS}, got {target!r}")
    for name in ("time", "N_p_mean", "D_f_mean", nf_column):
        if name not in frames:
            raise ValueError(f"frames lack column {name!r}")
    t = np.asarray(frames["time"], float)
    D_f = np.asarray(frames["D_f_mean"], float)
    N_p = np.asarray(frames["N_p_mean"], float)
    n_f = np.asarray(frames[nf_column], float)
    notes = []

    k2_fit = fit_k2(D_f / params.D_p, n_f)
    if model == "present":
        a3 = k2_fit.k2 / float(k2_from_characteristic(params.St_char, params.Co_char)) if a3 is None else a3
        fixed = {"a3": a3}
        k2 = float(k2_from_characteristic(params.St_char, params.Co_char, a3))
    else:
        fixed = {"k1": k1, "n_f_char": n_f_char, "D_f_char_over_D_p": D_f_char_over_D_p}
        k2 = khelifa_k2(D_f_char_over_D_p, n_f_char, k1)

    growth = fit_growth(t, N_p, params.N_p_in)
    if growth.N_p_eq >= params.N:
        notes.append(f"fitted N_p,eq = {growth.N_p_eq:g} reaches the cap N = {params.N}: "
                     "a1 is only a lower bound")
    a1 = growth.N_p_eq / equilibrium_np_uncapped(params, 1.0)
    a2 = growth.b / growth_rate(params, 1.0)

    if target == "Df":
        ok = np.isfinite(D_f)

        def residual(p):
            pred = _run_model(model, params, t[ok], np.exp(p[0]), np.exp(p[1]), fixed, clip=True)
            return (pred.D_f - D_f[ok]) / params.D_p

        sol = least_squares(residual, x0=[np.log(a1), np.log(a2)])
        a1, a2 = float(np.exp(sol.x[0])), float(np.exp(sol.x[1]))

    pred = _run_model(model, params, t, a1, a2, fixed)   # raises if n_f leaves [1, 3]
    ok_n = np.isfinite(n_f)
    r2 = {"D_f_mean": r_squared(D_f[np.isfinite(D_f)], pred.D_f[np.isfinite(D_f)]),
          nf_column: r_squared(n_f[ok_n], pred.n_f[ok_n]),
          "N_p_mean": r_squared(N_p, pred.N_p)}
    coefficients = {"a1": a1, "a2": a2, **({"a3": a3} if model == "present" else {"k1": k1})}
    return Calibration(model, target, coefficients, k2, r2, k2_fit, growth, notes)


@dataclass(frozen=True)
class LawFit:
    """``k_2 = prefactor * prod(x_i^exponent_i)`` fitted across runs.

    ``r_squared`` is in ``k_2`` (the paper's convention), ``r_squared_log`` in ``ln k_2``.
    """

    prefactor: float
    exponents: dict
    r_squared: float
    r_squared_log: float
    n_runs: int

    def predict(self, **variables) -> np.ndarray:
        """``k_2`` [-] of the fitted law at the given variables (same names as ``exponents``)."""
        out = self.prefactor
        for name, e in self.exponents.items():
            out = out * np.asarray(variables[name], float) ** e
        return out


def fit_power_law(variables: dict, k2, space: str = "linear") -> LawFit:
    """Fit ``k_2 = c prod(x^e)`` to runs: ``variables`` maps a name to one value per run.

    ``space = "log"``: linear least squares of ``ln k_2``; ``"linear"`` (default): then
    refined by least squares in ``k_2`` itself. Needs at least one more run than
    coefficients, and each variable must vary independently across runs.
    """
    if space not in ("linear", "log"):
        raise ValueError(f"space must be 'linear' or 'log', got {space!r}")
    names = list(variables)
    y = np.asarray(k2, float)
    X = [np.asarray(variables[n], float) for n in names]
    for name, x in zip(names, X):
        if x.shape != y.shape:
            raise ValueError(f"{name}: {x.size} values for {y.size} runs")
        if np.any(~np.isfinite(x)) or np.any(x <= 0.0):
            raise ValueError(f"{name} must be finite and > 0 in every run")
    if np.any(~np.isfinite(y)) or np.any(y <= 0.0):
        raise ValueError("k2 must be finite and > 0 in every run to fit a power law")
    n_coef = len(names) + 1
    if y.size <= n_coef:
        raise ValueError(f"{y.size} runs for {n_coef} coefficients: need at least {n_coef + 1}")
    A = np.column_stack([np.ones_like(y)] + [np.log(x) for x in X])
    if np.linalg.matrix_rank(A) < n_coef:
        raise ValueError(f"the runs do not vary {', '.join(names)} independently: "
                         "some exponents are undetermined")
    p, *_ = np.linalg.lstsq(A, np.log(y), rcond=None)
    if space == "linear":
        p = least_squares(lambda q: np.exp(A @ q) - y, x0=p).x
    pred = np.exp(A @ p)
    return LawFit(float(np.exp(p[0])), {n: float(e) for n, e in zip(names, p[1:])},
                  r_squared(y, pred), r_squared(np.log(y), np.log(pred)), int(y.size))


def fit_k2_law(St, Co, G, k2, space: str = "linear") -> LawFit:
    """Refit eq:fitting_k2, ``k_2 = c St^alpha Co^beta G^gamma`` (paper: 0.44, -0.018, 0.096, -1.5)."""
    return fit_power_law({"St": St, "Co": Co, "G": G}, k2, space)


def fit_k2_char_law(St_char, Co_char, k2, space: str = "linear") -> LawFit:
    """Refit eq:fitting_k2_char, ``k_2 = St_char^alpha Co_char^beta / C`` (paper: C = 1.3e5, -1.9, 0.1).

    Returned as a :class:`LawFit` with ``prefactor = 1/C``.
    """
    return fit_power_law({"St_char": St_char, "Co_char": Co_char}, k2, space)
