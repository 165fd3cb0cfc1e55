/* fix floc/resistance: the resistance forces of pair style floc -- lubrication between close
 * spheres and, with `pair_style floc ... drag yes`, the Stokes drag of every sphere --
 * integrated implicitly, after every other force of the step is known.
 *
 * The velocities seen in post_force are the half-step velocities v of velocity Verlet, and the
 * next half-step velocity is v' = v + dt M^-1 (F + f_R), F every other force on the atom
 * (pair forces, fix external, fix addforce, ...), f_R the resistance. Lubrication is linear in
 * the relative surface velocities, f_lub = -Gamma v' (Gamma = sum over lubricated pairs of
 * B_p^T diag(gamma_n, gamma_t, gamma_t) B_p, B_p the pair's relative surface velocity), taken at
 * the end of the step (backward Euler); the drag -gamma_d (v - u_f) of an atom is integrated
 * exactly over the step. Together, per step:
 *
 *     (D + Gamma) v' = D' v + F,     D = gamma_d / (1 - e^-h),  D' = gamma_d / (e^h - 1),
 *
 * h = gamma_d dt / m (D = D' = m/dt without drag; rotation has no drag). An isolated atom gets
 * the exact exponential relaxation towards F/gamma_d; the lubricated relative motion drifts at
 * exactly F/gamma under a sustained force F (where a per-pair exponential decay drifts too fast
 * by x / (1 - e^-x), x = gamma dt / m_eff); the scheme is unconditionally stable, never reverses
 * a relative velocity and only removes kinetic energy, in any cluster.
 *
 * The system is symmetric positive definite and sparse: it is solved by conjugate gradients
 * with a block-Jacobi preconditioner (per atom, the translational and the rotational 3x3
 * diagonal blocks of D + Gamma) over the atoms that have lubricated pairs, started from the last
 * step's lubrication force (kept per atom in fix floc/history, so that it migrates and
 * restarts with the atoms), until the preconditioned residual is below `tolerance` times that
 * of the right-hand side. The fluid velocity of the drag enters through F, as the force
 * gamma_d u_f of fix external or fix addforce.
 *
 * Created by pair floc (ID FLOC_RESISTANCE) as the last fix with post_force; users never
 * write it. Global vector (f_FLOC_RESISTANCE[i], for thermo output), over all ranks:
 *   1 CG iterations of the last solve         2 largest number of iterations so far
 *   3 lubricated pairs of the last step       4 relative residual of the last solve
 *   5 solves that stopped at the iteration limit
 *   6 collisions calibrated so far            7 of which had their stiffness lowered to stay
 *                                               resolved (overlap bound not reached)
 *   8 shortest calibrated collision, in time steps
 *   9 largest overlap of the last step, as a fraction of the pair's mean diameter
 *  10 fastest impact (normal relative speed at first overlap) so far
 *  11 CG iterations so far                  12 solves so far (11/12: mean iterations) */
#ifndef LMP_FIX_FLOC_RESISTANCE_H
#define LMP_FIX_FLOC_RESISTANCE_H

#include "fix.h"
#include "floc_engine.h"

#include <vector>

namespace LAMMPS_NS {

struct DragFactors {
  double diag, keep, phi, loss;    // D, D', phi, (m/dt)(1 - e^-h): see drag_factors()
  double inv_diag;                 // 1/D
};

class FixFlocResistance : public Fix {
 public:
  FixFlocResistance(class LAMMPS *, int, char **);
  ~FixFlocResistance() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  int FLOC_PACK_FORWARD_COMM(int, int *, double *, int, int *) override;
  void FLOC_UNPACK_FORWARD_COMM(int, int, double *) override;
  double compute_vector(int) override;
  double memory_usage() override;

  static constexpr int MAX_ITERATIONS = 500;

 private:
  class PairFloc *pair;
  class FixFlocHistory *history;

  // owned atoms of the lubrication network and per-atom compact index (-1: not in it)
  std::vector<int> net, cidx;
  std::vector<int> nbond;              // per owned atom: its lubricated pairs (transient)
  std::vector<int> netbonds, isolated; // indices of the pair's bonds: network, isolated pairs
  std::vector<int> ghosts;             // ghost endpoints of the network (compact index nn + g)
  struct NetLink {
    int a, b;                          // compact indices of the bond's atoms
    bool own_a, own_b;                 // owned by this rank
  };
  std::vector<NetLink> netlinks;       // per network bond
  std::vector<double> q_start;         // v* + delta_0 (then v'), compact with ghosts
  // per network atom, 6 components (v, omega): the diagonal D, the no-lubrication update v*,
  // the solution delta = v' - v*, the residual, preconditioned residual, search direction,
  // Gamma p, and Gamma (v* + delta); and 12: the inverted 3x3 blocks of the preconditioner
  std::vector<double> dmass, vstar, x, r, z, p, gp, y, precond;
  double **full;      // per atom (owned + ghost), the vector the matvec reads (6 wide)
  int nmax_full, comm_width;
  enum CommMode { COMM_COUNT, COMM_START, COMM_DIRECTION, COMM_FINAL };
  int comm_mode;    // what the forward communication carries (see pack_forward_comm)

  double last_iterations, last_pairs, last_residual;
  double collisions, capped, shortest_steps, fastest_impact, largest_overlap;
  int warned;
  mutable DragFactors cached;    // drag_factors() of the last atom asked for
  mutable double cached_mass, cached_radius, cached_dt, cached_mu;

  DragFactors drag_factors(int i) const;
  void gamma_times(const double *q, std::vector<double> &out,
                   std::vector<double> *diag = nullptr);
  void gather_ghosts(std::vector<double> &v);
  void tally_pair_virial(double r, const double *n, int a, int b, const double *F);
  void reset_indices();
  void schedule_reneighbor();
  void exchange(int width);
  void tally_virial(bool communicate);
  void solve_isolated_pairs(int vflag);
  int bond_count(int i) const;
};

}    // namespace LAMMPS_NS

#endif
