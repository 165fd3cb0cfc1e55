"""Particle and contact constants, written once: the case tables, the pair style's Python
front end, the placement, the analysis and the models read them from here. First the
paper's (Zhao et al., section 2 and the table of flocculation cases), then this project's
own defaults where the paper has none.

Lengths are fractions of the particle diameter where noted; everything else in the
paper's units (L0 = 1, U0 = 1, rho_f = 1).
"""
N_PARTICLES = 10_000     # primary particles per case
D_P = 0.008              # particle diameter (L0)
E_DRY = 0.97             # dry restitution coefficient (Biegert et al. 2017)
FRICTION = 0.15          # Coulomb friction coefficient mu_c
ZETA_MIN = 0.0015        # roughness zeta_min / D_p (lubrication saturates below)
H_CO = 0.05              # cohesion range h_co / D_p (below eq:cohesive force)
H_LUB = 0.1              # lubrication range h_lub / D_p
N_SUB = 15               # particle substeps per fluid step (dt_p = dt / 15)
T_C_OVER_DT = 10.0       # longest contact duration in fluid steps (T_c = 10 dt)

# this project's defaults (docs/pair_floc.md)
OVERLAP = 0.01           # largest overlap of rigid contacts under the reference load / D_p
RESISTANCE_TOLERANCE = 1e-3   # relative residual of the implicit lubrication/drag solve
