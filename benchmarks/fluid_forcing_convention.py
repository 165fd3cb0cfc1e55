"""Solver-free check of the forcing normalisation (paper eq. fluid momentum conservation, F_tur; Eswaran and Pope 1988).

With sigma^2 = D_s / (T_L Re^3), each Cartesian component of b a complex OU process with
<|b_j|^2> = 2 sigma^2 and the forcing field real over the N_F full-space modes
0 < |n| <= 2.3, Eswaran & Pope's estimate eps_T (coupler.fluid.forcing.
eswaran_pope_epsilon) is compared with the epsilon implied by table 2's eta,
eps = 1 / (Re^3 eta^4). Also: the OU amplitudes of coupler.fluid.forcing, sampled, have
the stated variance. Run: python benchmarks/fluid_forcing_convention.py
"""
import numpy as np

from coupler.fluid.forcing import EswaranPopeForcing, eswaran_pope_epsilon, forced_modes
from coupler.fluid.wavenumbers import Wavenumbers

# paper table tab:single-phase turbulence simulations: Re, D_s, eta
TABLE2 = {"Tur1": (5.0e3, 1.0e4, 2.64e-2), "Tur2": (2.0e3, 5.5e4, 1.83e-2),
          "Tur3": (3.0e3, 5.1e4, 1.8e-2), "Tur4": (4.0e3, 5.05e4, 1.79e-2),
          "Tur5": (5.0e3, 5.0e4, 1.8e-2), "Tur6": (5.0e3, 1.0e5, 1.48e-2),
          "Tur7": (5.0e3, 1.0e6, 8.6e-3), "Tur8": (5.0e3, 1.0e7, 5.2e-3)}


def main() -> None:
    n_f = 2 * len(forced_modes(2.3))
    print(f"forced modes: {len(forced_modes(2.3))} half-space, N_F = {n_f} full space")
    print(f"{'case':5s} {'eps_EP (N_F)':>13s} {'eps_EP (N_F/2)':>15s} {'eps(table eta)':>15s}"
          f" {'ratio':>6s}")
    for name, (re, d_s, eta) in TABLE2.items():
        sigma2 = d_s / re ** 3
        eps_t = eswaran_pope_epsilon(sigma2, 1.0, n_f)
        eps_half = eswaran_pope_epsilon(sigma2, 1.0, n_f // 2)
        eps_tab = 1.0 / (re ** 3 * eta ** 4)
        print(f"{name:5s} {eps_t:13.3e} {eps_half:15.3e} {eps_tab:15.3e} {eps_t / eps_tab:6.3f}")
    # sampled OU variance of the implementation
    f = EswaranPopeForcing(5e3, 5e4, 1.0, 2.3, 1, Wavenumbers(16, 0, 16))
    acc, m = 0.0, 0
    for i in range(20000):
        f.advance(0.05)
        if i > 200:
            acc += np.mean(np.abs(f.b) ** 2); m += 1
    print(f"OU: <|b_j|^2> / (2 sigma^2) = {acc / m / (2 * f.sigma2):.3f} (expected 1)")


if __name__ == "__main__":
    main()
