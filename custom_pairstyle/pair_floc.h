/* pair_style floc: interactions of wet, cohesive spheres (Zhao et al.; Biegert et al. 2017;
 * Vowinckel et al. 2019).
 *
 *   pair_style floc mu <mu> tc <T_c> [edry <e>] [friction <mu_c>] [zmin <f>] [hco <f>]
 *                   [hlub <f>] [lubrication stable|explicit|off] [lubtangential yes|no]
 *   pair_coeff I J <Co>
 *
 * Per pair, with gap zeta = r - R_a - R_b and fractions f of the mean diameter R_a + R_b:
 *   zeta < 0                 Hertz normal spring + dashpot calibrated at impact, tangential
 *                            spring-dashpot capped by Coulomb friction (history per pair)
 *   zmin < zeta <= hco       parabolic cohesion, maximum Co at hco/2
 *   0 < zeta <= hlub         Cox lubrication, normal (1/gap) and tangential (log), with the
 *                            gap held at zmin below it; integrated stably (see compute()).
 *
 * Neighbor lists are half lists with newton off, so a pair whose atoms live on two ranks is
 * evaluated on both; every pair is evaluated in the order of its atom tags, so both copies
 * give bit-identical forces and contact histories, independent of the rank count and of
 * the newton setting. Forces are applied to owned atoms only. */
#ifndef LMP_PAIR_FLOC_H
#define LMP_PAIR_FLOC_H

#include "pair.h"

#include "floc_forces.h"

#include <vector>

namespace LAMMPS_NS {

class PairFloc : public Pair {
 public:
  PairFloc(class LAMMPS *);
  ~PairFloc() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  double memory_usage() override;

  enum LubricationMode { LUB_OFF = 0, LUB_EXPLICIT = 1, LUB_STABLE = 2 };

 protected:
  // settings (fractions are of the pair's mean diameter R_a + R_b)
  double mu, t_c, e_dry, friction, zmin_frac, hco_frac, hlub_frac;
  int lub_mode, lub_tangential;
  FlocForces::RayFit rayfit;
  double kt_per_mass, dt_per_mass;    // tangential k_t and d_t are proportional to m_eff
  double **co;          // cohesive number per type pair
  double *maxrad;       // largest radius per type, for the type-based neighbor cutoff

  class FixFlocHistory *history;

  // a pair inside the lubrication range, kept between the passes of the stable scheme
  struct LubPair {
    int a, b;                 // local/ghost indices, tag(a) < tag(b)
    double n[3], la, lb;      // normal b->a, lever arms
    double vn, gt[3];         // normal and tangential relative surface velocity (a - b)
    double mn, mt;            // reduced masses for normal and tangential relative motion
    double cn, ct;            // fraction of vn and gt removed in one step (exact decay)
    double qa_n, qb_n, qa_t, qb_t;    // sqrt(c * share of atom a or b) per constraint kind
    double own_a, own_b;      // this pair's contribution to atom_load of a and b
  };
  std::vector<LubPair> lubpairs;
  int nmax_comm;
  double *atom_load;        // per atom (local + ghost): sum of sqrt(c share) of its pairs
  double *atom_bound;       // per atom: largest pair bound around it
  double *comm_array;       // which of the two the forward comm currently moves

  void allocate();
  void grow_atom_arrays();
  void contact(int a, int b, int nlocal, const double *n, double r, double zeta, double &fn,
               double *ft, double &energy);
  void add_lubrication_stable(int nlocal);
  void apply_pair_force(int a, int b, int nlocal, const double *fa, const double *n, double la,
                        double lb, const double *ft);
  double inertia(int i) const;
  double surface_velocity(int a, int b, const double *n, double la, double lb, double *gt) const;
};

}    // namespace LAMMPS_NS

#endif
