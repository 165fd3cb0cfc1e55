/* pair_style floc: interactions of wet, cohesive spheres (Zhao et al.; Biegert et al. 2017;
 * Vowinckel et al. 2019).
 *
 *   pair_style floc mu <mu> tc <T_c> [edry <e>] [friction <mu_c>] [zmin <f>] [hco <f>]
 *                   [hlub <f>] [lubrication stable|explicit|off] [lubtangential yes|no]
 *                   [overlap <f>|off] [fref <F>] [drag yes|no] [tolerance <t>]
 *   pair_coeff I J <Co>
 *
 * Per pair, with gap zeta = r - R_a - R_b and fractions f of the mean diameter R_a + R_b:
 *   zeta < 0                 Hertz normal spring + dashpot calibrated at impact (with a
 *                            stiffness floor that bounds the overlap), tangential
 *                            spring-dashpot capped by Coulomb friction (history per pair)
 *   zmin < zeta <= hco       parabolic cohesion, maximum Co at hco/2
 *   0 < zeta <= hlub         Cox lubrication, normal (1/gap) and tangential (log), with the
 *                            gap held at zmin below it.
 *
 * With `lubrication stable` the lubrication (and, with `drag yes`, the Stokes drag of every
 * sphere) is integrated implicitly by fix floc/resistance after every other force of the step
 * (fix_floc_resistance.h); this pair style collects the lubricated pairs for it.
 *
 * Neighbor lists are half lists with newton off, so a pair whose atoms live on two ranks is
 * evaluated on both; every pair is evaluated in the order of its atom tags, so both copies
 * give bit-identical forces and contact histories, independent of the rank count and of
 * the newton setting. Forces are applied to owned atoms only. */
#ifndef LMP_PAIR_FLOC_H
#define LMP_PAIR_FLOC_H

#include "pair.h"

#include "floc_engine.h"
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
  void read_restart(FILE * FLOC_RESTART_VERSION) override;
  void write_restart_settings(FILE *) override;
  void write_data(FILE *) override;
  void write_data_all(FILE *) override;
  void read_restart_settings(FILE * FLOC_RESTART_VERSION) override;
  void modify_params(int, char **) override;
  double memory_usage() override;

  enum LubricationMode { LUB_OFF = 0, LUB_EXPLICIT = 1, LUB_STABLE = 2 };

  // a pair inside the lubrication range, for the implicit solve of fix floc/resistance
  struct LubBond {
    int a, b;                 // local/ghost indices, tag(a) < tag(b)
    double n[3], r;           // unit normal b->a and centre distance
    double la, lb;            // lever arms of the gap point, la + lb = r
    double gamma_n, gamma_t;  // squeeze and shear resistances
  };
  // what fix floc/resistance reads after compute()
  const std::vector<LubBond> &lub_bonds() const { return lubbonds; }
  bool implicit_lubrication() const { return lub_mode == LUB_STABLE && mu > 0.0; }
  bool stokes_drag() const { return drag && mu > 0.0; }
  double viscosity() const { return mu; }
  double solver_tolerance() const { return tolerance; }
  // pair_modify reneighbor N / setup keep|solve (docs/pair_floc.md, "Exact restarts")
  bigint reneighbor_interval() const { return reneighbor_every; }
  bool keep_forces_at_setup() const { return setup_keep; }
  // contact diagnostics, this rank: collisions calibrated, of which capped for resolution,
  // the shortest calibrated collision in time steps, the fastest impact, the largest overlap
  // of this step (per mean diameter)
  struct ContactStats {
    double collisions, capped, shortest_steps, fastest_impact, largest_overlap;
  };
  const ContactStats &contact_stats() const { return stats; }
  // totals of the implicit solves of fix floc/resistance (kept here, so that they survive
  // the fix being moved behind a user's fix)
  struct SolverStats {
    double most_iterations, total_iterations, solves, unconverged;
  };
  SolverStats &solver_stats() { return solver; }

  static constexpr double MIN_CONTACT_STEPS = 10.0;    // time steps per resolved collision

 protected:
  // settings (fractions are of the pair's mean diameter R_a + R_b)
  double mu, t_c, e_dry, friction, zmin_frac, hco_frac, hlub_frac;
  double overlap_frac;  // bound of rigid contacts (0: the paper's calibration only)
  double fref;          // reference load of the static stiffness floor (< 0: the pair's Co)
  double tolerance;     // relative residual of the implicit resistance solve
  int lub_mode, lub_tangential, drag;
  bigint reneighbor_every;  // > 0: neighbor lists rebuilt at every multiple of this step
  bool setup_keep;          // a run's setup leaves the forces and the solver state alone
  FlocForces::RayFit rayfit;
  double **co;          // cohesive number per type pair
  double *maxrad;       // largest radius per type, for the type-based neighbor cutoff

  class FixFlocHistory *history;
  class FixFlocResistance *resistance;
  std::vector<LubBond> lubbonds;
  ContactStats stats;
  SolverStats solver;

  void allocate();
  void contact(int a, int b, int nlocal, const double *n, double r, double zeta, double &fn,
               double *ft, double &energy);
  void apply_pair_force(int a, int b, int nlocal, const double *fa, const double *n, double la,
                        double lb, const double *ft);
  double surface_velocity(int a, int b, const double *n, double la, double lb, double *gt) const;
  void place_resistance_fix();
};

}    // namespace LAMMPS_NS

#endif
