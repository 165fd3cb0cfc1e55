"""All floc analyses of paper section 4 in one pass over a dump trajectory.

:class:`FlocAnalysis` is an MDAnalysis ``AnalysisBase`` that drives
:class:`~coupler.analysis.statistics.FlocStatistics`,
:class:`~coupler.analysis.transitions.FlocTransitions` and, where the Kolmogorov length
``eta`` is known, :class:`~coupler.analysis.transitions.BigFlocGrowth` and (when the dump
has the sampled fluid velocity) :class:`~coupler.analysis.alignment.FlocAlignment`, frame
by frame with one shared :class:`~coupler.analysis.statistics.FlocFinder` (flocs detected
once per frame, the dump read once). ``_conclude`` adds the stage detection, the
eq:fitting_Df fit and the equilibrium size distribution of :mod:`coupler.analysis.stages`.
"""
from __future__ import annotations

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from . import stages
from .alignment import FLUID_VELOCITY_COLUMNS, FlocAlignment
from .flocs import HCO_DEFAULT
from .statistics import FlocFinder, FlocStatistics, atoms_of
from .transitions import BigFlocGrowth, FlocTransitions


class FlocAnalysis(AnalysisBase):
    """One-pass floc analysis (paper section 4). Lengths and times in simulation units.

    Parameters
    ----------
    universe : from :func:`~coupler.analysis.dump.open_dumps` or ``mda.Universe(path,
        format="FLOCDUMP")``, or an AtomGroup of it. The pass is sequential (MDAnalysis'
        ``serial`` backend only): the transitions and the growth episodes follow flocs from
        frame to frame, which split frame ranges cannot.
    hco : cohesive range fraction of the pair's mean diameter (default 0.05)
    eta : Kolmogorov length; without it theta_big, the big-floc transitions, Delta t_big,gro
        and the alignment classes are not computed (NaN / absent)
    dT : interval of the transitions (paper: 3)
    alignment : None (when the dump has ``d_ufx d_ufy d_ufz`` and eta is known), True or
        False. ``gradient``, ``align_dt``: see :class:`FlocAlignment`.
    eq_window : fraction of the run that defines N_f,eq (see :func:`stages.equilibrium_stage`)
    time_tol : frame-pairing tolerance of the transitions (see :class:`FlocTransitions`);
        with ``run(step=k)`` pass half the analysed frame interval

    Results
    -------
    ``results.statistics``, ``.transitions``, ``.big_growth`` (or None), ``.alignment`` (or
    None): the results of the child analyses; ``results.stage`` (dict of
    :func:`stages.equilibrium_stage`), ``results.fit`` (:func:`stages.fit_early_growth` up
    to t_eq), ``results.growth_rate`` (dict ``time, dDf_dt`` of the fit over its window),
    ``results.size_distribution`` (:func:`stages.size_distribution` over frames
    with t >= t_eq), ``results.d_p`` the mean primary diameter.
    """

    def __init__(self, universe, hco: float = HCO_DEFAULT, eta: float | None = None,
                 dT: float = 3.0, alignment: bool | None = None, gradient: str = "paper",
                 align_dt: float | None = None, eq_window: float = 1.0 / 3.0,
                 time_tol: float | None = None, **kwargs):
        trajectory, rows = atoms_of(universe)
        super().__init__(trajectory, **kwargs)
        self.finder = FlocFinder(hco, rows)
        self.eta = eta
        self.eq_window = eq_window
        self._children = {
            "statistics": FlocStatistics(universe, eta=eta, finder=self.finder),
            "transitions": FlocTransitions(universe, dT=dT, eta=eta, time_tol=time_tol,
                                           finder=self.finder),
        }
        data = trajectory.ts.data
        if eta is not None:
            self._children["big_growth"] = BigFlocGrowth(universe, eta, finder=self.finder)
        has_uf = all(c in data for c in FLUID_VELOCITY_COLUMNS)
        if alignment is None:
            alignment = has_uf and eta is not None
        if alignment:
            self._children["alignment"] = FlocAlignment(universe, eta, dt=align_dt,
                                                        gradient=gradient, finder=self.finder)
        radius = data.get("radius")
        self.d_p = (float(2.0 * np.mean(radius if rows is None else radius[rows]))
                    if radius is not None else np.nan)

    @property
    def analyses(self) -> tuple[str, ...]:
        """Names of the analyses driven in this pass (keys of ``results``)."""
        return tuple(self._children)

    def _prepare(self):
        for child in self._children.values():
            child.n_frames, child.frames, child.times = self.n_frames, self.frames, self.times
            child._prepare()

    def _single_frame(self):
        for child in self._children.values():
            child._ts, child._frame_index = self._ts, self._frame_index
            child._single_frame()

    def _conclude(self):
        for name, child in self._children.items():
            child._conclude()
            self.results[name] = child.results
        for name in ("big_growth", "alignment"):
            self.results.setdefault(name, None)
        frames = self.results.statistics.frames
        stage = stages.equilibrium_stage(frames["time"], frames["N_f"], self.eq_window)
        # an aggregation-breakage equilibrium breaks flocs; a frozen state does not
        tr = self.results.transitions.table
        late = tr["t_start"] >= stage["window_start"] if tr["t_start"].size else np.zeros(0, bool)
        stage["breakage"] = float(np.mean(tr["theta_br"][late])) if late.any() else np.nan
        self.results.stage = stage
        t_eq = stage["t_eq"] if np.isfinite(stage["t_eq"]) else None
        fit = stages.fit_early_growth(frames["time"], frames["D_f_mean"], self.d_p, t_max=t_eq)
        window = frames["time"][frames["time"] <= fit["t_max"]] if np.isfinite(fit["b1"]) \
            else np.empty(0)
        self.results.fit = fit
        self.results.growth_rate = {"time": window,                  # fig:Df_speed_t_varying_G
                                    "dDf_dt": stages.growth_rate(fit, window)}
        fl = self.results.statistics.flocs
        after = fl["time"] >= (t_eq if t_eq is not None else -np.inf)
        self.results.size_distribution = stages.size_distribution(fl["D_f"][after], self.d_p)
        self.results.d_p = self.d_p
