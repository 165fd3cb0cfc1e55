"""The paper's semi-empirical flocculation models (section 5), in pure numpy/scipy.

Modules, one idea each (tab:model list is :data:`MODEL_LIST`):

* :mod:`.parameters`  -- :class:`FlocParameters`, ``u_char``, ``St_char`` (eq:St_char),
  ``Co_char`` (eq:Co_char), conversion of laboratory (SI) values
* :mod:`.paper_cases` -- the paper's Tur1-8 / Flo1-15 tables
* :mod:`.fractal`     -- eq:power_nf_Df, eq:k2_Khelifa, eq:fitting_k2, eq:fitting_k2_char,
  eq:fitting_nf
* :mod:`.zhao2020`    -- eq:new model with a constant fractal dimension
* :mod:`.variable_nf` -- the present and the combined model (fixed-point solve for ``n_f``)
* :mod:`.calibration` -- fits of ``k_2``, ``a_1, a_2, a_3`` and of the ``k_2`` laws
* :mod:`.maggi`       -- appendix A conversion of Maggi (2007) data
* :mod:`.frames_io`, :mod:`.plots` -- reading ``frames.csv``, the figures

All quantities are in the paper's dimensionless units (see :mod:`.parameters`).
"""
from .calibration import calibrate, fit_growth, fit_k2, fit_k2_char_law, fit_k2_law
from .fractal import (k2_from_characteristic, k2_from_st_co_g, khelifa_k2, new_relation_nf,
                      power_law_nf)
from .maggi import convert_maggi, invert_maggi
from .paper_cases import all_paper_cases, paper_case
from .parameters import FlocParameters, from_dimensional
from .variable_nf import (MODEL_LIST, FractalConvergenceError, FractalDimensionError,
                          combined_model, present_model, solve_fractal_dimension)
from .zhao2020 import ModelPrediction, equilibrium_np, growth_rate, zhao2020_model

__all__ = [
    "FlocParameters", "from_dimensional", "paper_case", "all_paper_cases",
    "power_law_nf", "khelifa_k2", "k2_from_st_co_g", "k2_from_characteristic", "new_relation_nf",
    "equilibrium_np", "growth_rate", "zhao2020_model", "ModelPrediction",
    "solve_fractal_dimension", "present_model", "combined_model", "MODEL_LIST",
    "FractalDimensionError", "FractalConvergenceError",
    "fit_k2", "fit_growth", "calibrate", "fit_k2_law", "fit_k2_char_law",
    "convert_maggi", "invert_maggi",
]
