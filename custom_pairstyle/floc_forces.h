/* Stateless force laws of pair style floc, one small function per law with its citation.
 *
 * Conventions: for a pair (a, b), n is the unit vector from b to a, zeta the surface gap
 * (negative in contact), every scalar force here is the magnitude along the sign stated in
 * its comment. Dimensionless units of Zhao et al.: box 1, velocity 1, fluid density 1,
 * mu = 1/Re. */
#ifndef FLOC_FORCES_H
#define FLOC_FORCES_H

#include <algorithm>
#include <cmath>

namespace FlocForces {

constexpr double PI = 3.14159265358979323846;

/* ---- contact: Biegert, Vowinckel & Meiburg (2017), "adaptive collision time model" ---- */

// Dimensionless damping lambda and contact-time factor of the Hertzian spring + linear
// dashpot, from the explicit fit of Ray, Kempe & Froehlich (2015) (Biegert et al. eqs. 17-20):
//   eta = ln(e)^2, lambda = [-C eta/2 + sqrt(C^2 eta^2/4 + alpha^2 tau0^2 eta)] / (alpha^2 tau0^2),
//   t* = sqrt(1 - A lambda - B lambda^2) T_c / tau0.
// Against the exact solution of m x'' = -k x^(3/2) - d x' (an ODE solve): the restitution is
// within 1.3e-5 for e >= 0.9, 2.6e-4 at e = 0.8, 0.44% at e = 0.6 (0.5973) and 1.2% at e = 0.5;
// the duration within 2.1e-4 of T_c for 0.5 <= e <= 0.97.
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

// Hertz stiffness (force = k_n overlap^(3/2)) for which a collision at impact speed u lasts
// t_c with the fit's damping (Biegert et al. eq. 17): k_n = m_eff / sqrt(u t*^5).
inline double hertz_stiffness_for_duration(const RayFit &fit, double m_eff, double u, double t_c)
{
  const double tstar = fit.tstar_per_tc * t_c;
  return m_eff / std::sqrt(u * std::pow(tstar, 5));
}

// The inverse: duration of a collision at impact speed u with stiffness k_n,
// t* = (m_eff^2 / (k_n^2 u))^(1/5), T = t* / (t*/T_c).
inline double hertz_duration(const RayFit &fit, double m_eff, double u, double k_n)
{
  return std::pow(m_eff * m_eff / (k_n * k_n * u), 0.2) / fit.tstar_per_tc;
}

// Dashpot giving restitution e_dry to a collision of duration t_c (Biegert et al. eq. 18):
// d_n = 2 lambda m_eff / t*.
inline double hertz_damping(const RayFit &fit, double m_eff, double t_c)
{
  return 2.0 * fit.lambda * m_eff / (fit.tstar_per_tc * t_c);
}

// Stiffness floors of rigid contacts. Static: a sustained load F compresses a Hertz contact by
// (F/k_n)^(2/3), so k_n >= F / delta^(3/2) keeps it below delta. Dynamic: the undamped Hertz
// collision at impact speed u reaches the overlap (5 m_eff u^2 / (4 k_n))^(2/5) (Johnson 1985,
// ch. 11), so k_n >= 5 m_eff u^2 / (4 delta^(5/2)) keeps its peak below delta.
inline double stiffness_for_static_overlap(double force, double delta)
{
  return force / (delta * std::sqrt(delta));
}

inline double stiffness_for_peak_overlap(double m_eff, double u, double delta)
{
  return 1.25 * m_eff * u * u / (delta * delta * std::sqrt(delta));
}

// Tangential spring and dashpot (Biegert et al. eqs. 24-26) for a contact of duration t_c:
// k_t = kappa m_eff pi^2 / t_c^2, kappa = 2(1-nu)/(2-nu) with Poisson ratio nu = 0.22, and
// d_t = 2 sqrt(m_eff k_t) (-ln e) / sqrt(pi^2 + ln^2 e).
inline void tangential_coefficients(double m_eff, double t_c, double e_dry, double &k_t,
                                    double &d_t)
{
  const double nu = 0.22, kappa = 2.0 * (1.0 - nu) / (2.0 - nu);
  const double le = std::log(e_dry);
  k_t = kappa * m_eff * PI * PI / (t_c * t_c);
  d_t = 2.0 * std::sqrt(m_eff * k_t) * (-le) / std::sqrt(PI * PI + le * le);
}

// Per-collision coefficients of a contact, set at its first overlap.
struct ContactCoefficients {
  double k_n, d_n;     // normal Hertz stiffness and dashpot
  double k_t, d_t;     // tangential spring and dashpot
  double duration;     // duration of a collision at the calibration speed with k_n
  bool capped;         // k_n was lowered to keep the collision resolved (overlap bound missed)
};

// The calibration rule of pair floc (docs/pair_floc.md, "Contact stiffness"):
//  1. Biegert et al.: k_n makes a collision at u_cal = max(u_in, floor) last t_c.
//  2. Rigid contacts (delta_ref > 0): k_n is raised to the static floor k_static (a reference
//     load compresses the contact by at most delta_ref) and to the dynamic floor (the impact
//     at u_in overlaps by at most delta_ref).
//  3. Resolution: k_n is lowered, if needed, so that a collision at u_res lasts >= t_min.
//  4. The dashpot gives restitution e_dry at u_cal with this k_n (Ray et al.'s fit); the
//     tangential spring has the period of that collision, kept within [t_min, t_c].
// With delta_ref = 0 and t_c >= t_min this is exactly Biegert et al.'s adaptive model.
inline ContactCoefficients calibrate_contact(const RayFit &fit, double e_dry, double m_eff,
                                             double u_in, double u_cal, double t_c,
                                             double k_static, double delta_ref, double u_res,
                                             double t_min)
{
  ContactCoefficients c;
  c.k_n = hertz_stiffness_for_duration(fit, m_eff, u_cal, t_c);
  if (delta_ref > 0.0)
    c.k_n = std::max(c.k_n, std::max(k_static, stiffness_for_peak_overlap(m_eff, u_in, delta_ref)));
  c.capped = false;
  if (u_res > 0.0) {
    const double k_res = hertz_stiffness_for_duration(fit, m_eff, u_res, t_min);
    if (c.k_n > k_res) {
      c.k_n = k_res;
      c.capped = true;
    }
  }
  c.duration = hertz_duration(fit, m_eff, u_cal, c.k_n);
  c.d_n = hertz_damping(fit, m_eff, c.duration);
  const double t_tan = std::min(t_c, std::max(t_min, c.duration));
  tangential_coefficients(m_eff, t_tan, e_dry, c.k_t, c.d_t);
  return c;
}

/* ---- Stokes drag (the paper's eq. particle motion) ---- */

// Resistance 3 pi mu D of a sphere of diameter D: force -3 pi mu D (u_p - u_f).
inline double stokes_resistance(double mu, double diameter)
{
  return 3.0 * PI * mu * diameter;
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

}    // namespace FlocForces

#endif
