/* Stateless force laws of pair style floc, one small function per law with its citation.
 *
 * Conventions: for a pair (a, b), n is the unit vector from b to a, zeta the surface gap
 * (negative in contact), every scalar force here is the magnitude along the sign stated in
 * its comment. Dimensionless units of Zhao et al.: box 1, velocity 1, fluid density 1,
 * mu = 1/Re. */
#ifndef FLOC_FORCES_H
#define FLOC_FORCES_H

#include <cmath>

namespace FlocForces {

constexpr double PI = 3.14159265358979323846;

/* ---- contact: Biegert, Vowinckel & Meiburg (2017), "adaptive collision time model" ---- */

// Dimensionless damping lambda and contact-time factor of the Hertzian spring + linear
// dashpot, from the explicit fit of Ray, Kempe & Froehlich (2015) (Biegert et al. eqs. 17-20):
//   eta = ln(e)^2, lambda = [-C eta/2 + sqrt(C^2 eta^2/4 + alpha^2 tau0^2 eta)] / (alpha^2 tau0^2),
//   t* = sqrt(1 - A lambda - B lambda^2) T_c / tau0.
// Accurate to <1e-5 in e and T_c for e >= 0.5 (checked against the exact ODE solution in the
// tests); it degrades for very inelastic contacts (10% in T_c at e = 0.1).
struct RayFit {
  double lambda;        // dimensionless damping, d_n = 2 lambda m_eff / t*
  double tstar_per_tc;  // t* / T_c
};

inline RayFit ray_fit(double e_dry)
{
  const double A = 0.716, B = 0.830, C = 0.744, alpha = 1.111, tau0 = 3.218;
  const double eta = std::log(e_dry) * std::log(e_dry);
  const double at2 = alpha * alpha * tau0 * tau0;
  const double lambda = (-C * eta / 2.0 + std::sqrt(C * C * eta * eta / 4.0 + at2 * eta)) / at2;
  return {lambda, std::sqrt(1.0 - A * lambda - B * lambda * lambda) / tau0};
}

// Biegert et al. eq. 23: impact velocities below u_crit = 9 St_crit mu / (rho_p D_p) are raised
// to it when calibrating, so that slow, enduring (cohesive) contacts keep a finite stiffness.
inline double impact_velocity_floor(double mu, double rho_p, double d_p, double st_crit = 5.0)
{
  return 9.0 * st_crit * mu / (rho_p * d_p);
}

// Per-collision normal coefficients (Biegert et al. eqs. 17-18), so that a collision with
// impact velocity u_in lasts T_c and rebounds with restitution e_dry:
//   k_n = m_eff / sqrt(u_in t*^5)  (force = k_n overlap^(3/2)),  d_n = 2 lambda m_eff / t*.
inline void hertz_coefficients(const RayFit &fit, double m_eff, double u_in, double t_c,
                               double &k_n, double &d_n)
{
  const double tstar = fit.tstar_per_tc * t_c;
  k_n = m_eff / std::sqrt(u_in * std::pow(tstar, 5));
  d_n = 2.0 * fit.lambda * m_eff / tstar;
}

// Tangential spring and dashpot (Biegert et al. eqs. 24-26): k_t = kappa m_eff pi^2 / T_c^2,
// kappa = 2(1-nu)/(2-nu) with Poisson ratio nu = 0.22, and
// d_t = 2 sqrt(m_eff k_t) (-ln e) / sqrt(pi^2 + ln^2 e).
inline void tangential_coefficients(double m_eff, double t_c, double e_dry, double &k_t,
                                    double &d_t)
{
  const double nu = 0.22, kappa = 2.0 * (1.0 - nu) / (2.0 - nu);
  const double le = std::log(e_dry);
  k_t = kappa * m_eff * PI * PI / (t_c * t_c);
  d_t = 2.0 * std::sqrt(m_eff * k_t) * (-le) / std::sqrt(PI * PI + le * le);
}

/* ---- cohesion: Vowinckel et al. (2019), the paper's F_coh ---- */

// Attractive magnitude (pulls a towards b): 4 Co (h_co zeta - zeta^2) / h_co^2 for
// zeta_min < zeta <= h_co, zero otherwise; its maximum Co is reached at zeta = h_co / 2.
inline double cohesion(double zeta, double zeta_min, double h_co, double co)
{
  if (zeta <= zeta_min || zeta > h_co) return 0.0;
  return 4.0 * co * (h_co * zeta - zeta * zeta) / (h_co * h_co);
}

// Potential energy of the cohesive force, U(zeta) = -int_zeta^h_co F dz (U = 0 beyond h_co).
inline double cohesion_energy(double zeta, double zeta_min, double h_co, double co)
{
  if (zeta > h_co) return 0.0;
  if (zeta < zeta_min) zeta = zeta_min;
  const double h = h_co;
  return -4.0 * co / (h * h) * (h * (h * h - zeta * zeta) / 2.0 - (h * h * h - zeta * zeta * zeta) / 3.0);
}

/* ---- lubrication: Cox (1967); resistance functions of Jeffrey & Onishi (1984) ---- */

// Normal squeeze resistance gamma_n, force -gamma_n g_n: leading term of X^A_11,
// 6 pi mu a_1 * 2 beta^2/(1+beta)^3 / xi with xi = 2 gap/(a_1+a_2), which equals
// 6 pi mu R_eff^2 / gap for any radius ratio beta = a_2/a_1 (R_eff = a_1 a_2/(a_1+a_2)).
inline double squeeze_resistance(double mu, double r_eff, double gap)
{
  return 6.0 * PI * mu * r_eff * r_eff / gap;
}

// Tangential (shear) resistance gamma_t, force -gamma_t g_t: leading logarithmic term of
// Y^A_11, 6 pi mu a_1 * 4 beta (2 + beta + 2 beta^2) / (15 (1+beta)^3) * ln(1/xi),
// xi = 2 gap/(a_1+a_2) (equal spheres: pi mu a ln(a/gap)). Symmetric in (a_1, a_2).
inline double shear_resistance(double mu, double a1, double a2, double gap)
{
  const double beta = a2 / a1;
  const double g2 = 4.0 * beta * (2.0 + beta + 2.0 * beta * beta) /
      (15.0 * (1.0 + beta) * (1.0 + beta) * (1.0 + beta));
  return 6.0 * PI * mu * a1 * g2 * std::log((a1 + a2) / (2.0 * gap));
}

// Fraction of a relative velocity removed over one step dt by a linear resistance gamma acting
// on a reduced mass m: the exact solution g(t+dt) = g(t) exp(-gamma dt/m) removes 1 - exp(-x).
inline double exact_decay_fraction(double gamma, double dt, double m)
{
  return -std::expm1(-gamma * dt / m);
}

}    // namespace FlocForces

#endif
