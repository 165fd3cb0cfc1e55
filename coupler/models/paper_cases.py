"""The paper's turbulence and flocculation cases, as published (reference data, not results).

``TURBULENCE`` is tab:single-phase turbulence simulations (``Re, D_s, Re_lambda, eta,
u_rms, G``); ``FLOCCULATION`` is tab:flocculation cases (flow, ``eta/D_p, rho_s, St, Co,
G``). :func:`paper_case` combines them into :class:`FlocParameters` with ``N = 10,000``,
``D_p = 0.008`` and ``phi_p = 2.68e-3`` (tab:table1), no settling (``W = 0``) and all
particles initially single (``N_p,in = 1``).
"""
from __future__ import annotations

from .parameters import FlocParameters

# tab:single-phase turbulence simulations: name -> (Re, D_s, Re_lambda, eta, u_rms, G)
TURBULENCE = {
    "Tur1": (5.0e3, 1.0e4, 9.72, 2.64e-2, 1.2e-2, 0.29),
    "Tur2": (2.0e3, 5.5e4, 16.05, 1.83e-2, 5.56e-2, 1.49),
    "Tur3": (3.0e3, 5.1e4, 16.97, 1.8e-2, 3.88e-2, 1.03),
    "Tur4": (4.0e3, 5.05e4, 17.25, 1.79e-2, 2.94e-2, 0.78),
    "Tur5": (5.0e3, 5.0e4, 15.21, 1.8e-2, 2.2e-2, 0.62),
    "Tur6": (5.0e3, 1.0e5, 21.83, 1.48e-2, 3.2e-2, 0.91),
    "Tur7": (5.0e3, 1.0e6, 34.65, 8.6e-3, 6.88e-2, 2.7),
    "Tur8": (5.0e3, 1.0e7, 50.34, 5.2e-3, 1.38e-1, 7.4),
}

# tab:flocculation cases: name -> (turbulent flow, eta/D_p, rho_s, St, Co, G)
FLOCCULATION = {
    "Flo1": ("Tur1", 3.30, 2.65, 0.02, 4.0e-10, 0.29),
    "Flo2": ("Tur1", 3.30, 2.65, 0.02, 6.0e-9, 0.29),
    "Flo3": ("Tur1", 3.30, 2.65, 0.02, 3.0e-8, 0.29),
    "Flo4": ("Tur1", 3.30, 2.65, 0.02, 6.0e-8, 0.29),
    "Flo5": ("Tur1", 3.30, 2.65, 0.02, 1.2e-7, 0.29),
    "Flo6": ("Tur2", 2.28, 2.65, 0.06, 1.2e-7, 1.49),
    "Flo7": ("Tur3", 2.25, 2.65, 0.06, 1.2e-7, 1.03),
    "Flo8": ("Tur4", 2.24, 2.65, 0.06, 1.2e-7, 0.78),
    "Flo9": ("Tur5", 2.25, 2.65, 0.06, 1.2e-7, 0.62),
    "Flo10": ("Tur6", 1.85, 2.65, 0.10, 1.2e-7, 0.91),
    "Flo11": ("Tur6", 1.85, 10.0, 0.38, 1.2e-7, 0.91),
    "Flo12": ("Tur6", 1.85, 20.0, 0.77, 1.2e-7, 0.91),
    "Flo13": ("Tur6", 1.85, 50.0, 1.92, 1.2e-7, 0.91),
    "Flo14": ("Tur7", 1.08, 2.65, 0.38, 1.2e-7, 2.7),
    "Flo15": ("Tur8", 0.65, 2.65, 1.25, 1.2e-7, 7.4),
}

PAPER_D_P = 8.0e-3
PAPER_N = 10_000
PAPER_PHI_P = 2.68e-3


def paper_case(name: str) -> FlocParameters:
    """:class:`FlocParameters` of the paper's case ``name`` (``"Flo1"`` ... ``"Flo15"``).

    ``eta`` [L0] is the Kolmogorov length of the turbulent flow (table 2), ``Re`` its
    Reynolds number; ``G``, ``St``, ``Co`` and ``rho_s`` are the values of
    tab:flocculation cases.
    """
    key = name.strip()
    match = {k.lower(): k for k in FLOCCULATION}.get(key.lower())
    if match is None:
        raise KeyError(f"unknown paper case {name!r}; known: {', '.join(FLOCCULATION)}")
    flow, _eta_over_dp, rho_s, St, Co, G = FLOCCULATION[match]
    Re, _ds, _re_lambda, eta, _u_rms, _g = TURBULENCE[flow]
    return FlocParameters(Re=Re, eta=eta, G=G, rho_s=rho_s, Co=Co, St=St, D_p=PAPER_D_P,
                          N=PAPER_N, phi_p=PAPER_PHI_P, name=match)


def all_paper_cases() -> list[FlocParameters]:
    """:func:`paper_case` for Flo1 ... Flo15, in table order."""
    return [paper_case(name) for name in FLOCCULATION]
