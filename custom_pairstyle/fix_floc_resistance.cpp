#include "fix_floc_resistance.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_floc_history.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "pair_floc.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

constexpr int W = 6;    // unknowns per atom: velocity and angular velocity


inline double dot3(const double *a, const double *b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

inline void cross3(const double *a, const double *b, double *c)
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

/* Resistance of one lubricated pair to the generalised velocities qa, qb (v, omega of its two
   atoms): the relative surface velocity g = v_a - v_b - (la w_a + lb w_b) x n, the resistance
   F = gamma_n (g.n) n + gamma_t g_t (the lubrication force on a is -F) and n x F. */
inline void bond_resistance(const PairFloc::LubBond &bd, const double *qa, const double *qb,
                            double *F, double *nxF)
{
  const double *n = bd.n;
  double dv[3], w[3], wxn[3], gt[3];
  for (int d = 0; d < 3; d++) {
    dv[d] = qa[d] - qb[d];
    w[d] = bd.la * qa[3 + d] + bd.lb * qb[3 + d];
  }
  cross3(w, n, wxn);
  const double gn = dot3(dv, n);
  for (int d = 0; d < 3; d++) {
    gt[d] = dv[d] - gn * n[d] - wxn[d];
    F[d] = bd.gamma_n * gn * n[d] + bd.gamma_t * gt[d];
  }
  cross3(n, gt, nxF);
  for (int d = 0; d < 3; d++) nxF[d] *= bd.gamma_t;
}

}    // namespace

FixFlocResistance::FixFlocResistance(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), pair(nullptr), history(nullptr), full(nullptr), nmax_full(0),
    comm_width(0), comm_mode(COMM_START), last_iterations(0.0), most_iterations(0.0), last_pairs(0.0),
    last_residual(0.0), unconverged(0.0), collisions(0.0), capped(0.0), shortest_steps(0.0),
    fastest_impact(0.0), largest_overlap(0.0), warned(0)
{
  if (narg != 3) error->all(FLERR, "Illegal fix floc/resistance command: it takes no arguments");
  comm_forward = W;
  vector_flag = 1;
  size_vector = 10;
  global_freq = 1;
  extvector = 0;
  virial_global_flag = virial_peratom_flag = 1;
  thermo_virial = 1;
}

FixFlocResistance::~FixFlocResistance()
{
  memory->destroy(full);
}

int FixFlocResistance::setmask()
{
  return POST_FORCE;
}

void FixFlocResistance::init()
{
  pair = dynamic_cast<PairFloc *>(force->pair);
  if (!pair) error->all(FLERR, "fix floc/resistance requires pair_style floc (not hybrid)");
  history = dynamic_cast<FixFlocHistory *>(modify->get_fix_by_id("FLOC_HISTORY"));
  if (!history) error->all(FLERR, "fix floc/resistance: fix FLOC_HISTORY of pair floc is missing");
}

// A run's setup evaluates every force from the full-step velocities; the resistance follows
// (as every velocity-dependent force of LAMMPS does there).
void FixFlocResistance::setup(int vflag)
{
  post_force(vflag);
}

/* Drag factors of owned atom i for the step (class comment): the diagonal D and the factor D'
   of the old velocity in the system, and for the force that realises v' = e^-h v +
   (1 - e^-h)(F + f_lub)/gamma_d: phi = (1 - e^-h)/h, the weight of F + f_lub, and
   loss = (m/dt)(1 - e^-h), the coefficient of -v. Without drag D = D' = m/dt, phi = 1,
   loss = 0. */
DragFactors FixFlocResistance::drag_factors(int i) const
{
  const double m = atom->rmass[i], dt = update->dt;
  if (!pair->stokes_drag()) return {m / dt, m / dt, 1.0, 0.0};
  const double gamma = FlocForces::stokes_resistance(pair->viscosity(), 2.0 * atom->radius[i]);
  const double h = gamma * dt / m;
  const double lost = -std::expm1(-h);    // 1 - e^-h
  return {gamma / lost, gamma / std::expm1(h), lost / h, m * lost / dt};
}

void FixFlocResistance::post_force(int vflag)
{
  v_init(vflag);
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const double dt = update->dt;
  double **v = atom->v, **omega = atom->omega, **f = atom->f, **torque = atom->torque;
  double *rmass = atom->rmass, *radius = atom->radius;
  const std::vector<PairFloc::LubBond> &bonds = pair->lub_bonds();

  // ---- the network: owned atoms with lubricated pairs; global flags and diagnostics
  if ((int) cidx.size() < nall) cidx.resize(nall, -1);
  net.clear();
  int ghost_endpoint = 0;
  double own_pairs = 0.0;
  for (const auto &bd : bonds) {
    for (int e : {bd.a, bd.b}) {
      if (e >= nlocal) ghost_endpoint = 1;
      else if (cidx[e] < 0) {
        cidx[e] = (int) net.size();
        net.push_back(e);
      }
    }
    if (bd.a < nlocal) own_pairs += 1.0;    // a pair split over two ranks counted once
  }
  const PairFloc::ContactStats &cs = pair->contact_stats();
  double mx[5] = {bonds.empty() ? 0.0 : 1.0, (double) ghost_endpoint, cs.largest_overlap,
                  -cs.shortest_steps, cs.fastest_impact};
  double sm[3] = {own_pairs, cs.collisions, cs.capped}, gmx[5], gsm[3];
  MPI_Allreduce(mx, gmx, 5, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(sm, gsm, 3, MPI_DOUBLE, MPI_SUM, world);
  const bool solve = gmx[0] > 0.0, communicate = gmx[1] > 0.0;
  largest_overlap = gmx[2];
  shortest_steps = -gmx[3];
  fastest_impact = gmx[4];
  last_pairs = gsm[0];
  collisions = gsm[1];
  capped = gsm[2];

  // ---- atoms outside the network: the exact drag update alone
  const bool drag = pair->stokes_drag();
  if (drag)
    for (int i = 0; i < nlocal; i++) {
      if (cidx[i] >= 0) continue;
      double *res = history->resistance(i);
      for (int m = 0; m < W; m++) res[m] = 0.0;
      const DragFactors df = drag_factors(i);
      for (int d = 0; d < 3; d++) f[i][d] = df.phi * f[i][d] - df.loss * v[i][d];
    }
  last_iterations = 0.0;
  last_residual = 0.0;
  if (!solve) return;

  // ---- right-hand side: no-lubrication update v*; warm start delta_0 = D^-1 f_lub, the
  // lubrication force the atom felt last time it was in the network
  const int nn = (int) net.size();
  for (auto *vec : {&dmass, &precond, &vstar, &x, &r, &z, &p, &gp, &y}) vec->resize(W * nn);
  std::fill(precond.begin(), precond.end(), 0.0);
  if (atom->nmax > nmax_full) {
    nmax_full = atom->nmax;
    memory->destroy(full);
    memory->create(full, nmax_full, W, "floc/resistance:full");
  }
  for (int k = 0; k < nn; k++) {
    const int i = net[k];
    const DragFactors df = drag_factors(i);
    const double irot = 0.4 * rmass[i] * radius[i] * radius[i];    // solid sphere
    const double *res = history->resistance(i);
    double *q = &vstar[W * k], *d = &dmass[W * k], *other = &z[W * k], *row = full[i];
    for (int c = 0; c < 3; c++) {
      q[c] = (df.keep * v[i][c] + f[i][c]) / df.diag;
      q[3 + c] = omega[i][c] + dt * torque[i][c] / irot;
      d[c] = df.diag;
      d[3 + c] = irot / dt;
      other[c] = f[i][c];          // the other forces, the scale of the stopping test
      other[3 + c] = torque[i][c];
    }
    for (int c = 0; c < W; c++) {
      x[W * k + c] = res[c] / d[c];
      row[c] = q[c] + x[W * k + c];    // v* + delta_0
    }
  }
  if (communicate) {
    comm_mode = COMM_START;
    exchange(W);
  }

  // first pass: y = Gamma (v* + delta_0) and the Jacobi preconditioner D + diag(Gamma)
  gamma_times(y);
  for (const auto &bd : bonds) {
    for (int side = 0; side < 2; side++) {
      const int e = side ? bd.b : bd.a;
      if (e >= nlocal) continue;
      const double l = side ? bd.lb : bd.la;
      double *pc = &precond[W * cidx[e]];
      for (int c = 0; c < 3; c++) {
        const double nn2 = bd.n[c] * bd.n[c];
        pc[c] += bd.gamma_n * nn2 + bd.gamma_t * (1.0 - nn2);
        pc[3 + c] += l * l * bd.gamma_t * (1.0 - nn2);
      }
    }
  }
  // residual of the warm start r0 = b - (D + Gamma) delta_0 = -Gamma (v* + delta_0) - D delta_0;
  // stop when |r|_P < tol (|F|_P + |f_lub|_P), the P^-1-weighted norms of the residual, the
  // other forces and the lubrication forces (preconditioner P = D + diag(Gamma))
  double sums[3] = {0.0, 0.0, 0.0}, gsums[3];    // r.z, F.F/P, y.y/P
  for (int m = 0; m < W * nn; m++) {
    precond[m] = 1.0 / (precond[m] + dmass[m]);     // stored as its inverse
    r[m] = -y[m] - dmass[m] * x[m];
    p[m] = r[m] * precond[m];
    sums[0] += r[m] * p[m];
    sums[1] += z[m] * z[m] * precond[m];
    sums[2] += y[m] * y[m] * precond[m];
  }
  MPI_Allreduce(sums, gsums, 3, MPI_DOUBLE, MPI_SUM, world);
  double rz = gsums[0];
  const double force_scale = gsums[1];
  double scale2 = force_scale + gsums[2];

  // ---- preconditioned conjugate gradients on (D + Gamma) delta = -Gamma v*
  const double tol2 = pair->solver_tolerance() * pair->solver_tolerance();
  int it = 0;
  while (rz > tol2 * scale2 && it < MAX_ITERATIONS) {
    for (int k = 0; k < nn; k++) memcpy(full[net[k]], &p[W * k], W * sizeof(double));
    if (communicate) {
      comm_mode = COMM_DIRECTION;
      exchange(W);
    }
    gamma_times(gp);
    double pq = 0.0, gpq;
    for (int m = 0; m < W * nn; m++) {
      z[m] = dmass[m] * p[m] + gp[m];             // q = (D + Gamma) p, held in z
      pq += p[m] * z[m];
    }
    MPI_Allreduce(&pq, &gpq, 1, MPI_DOUBLE, MPI_SUM, world);
    if (!(gpq > 0.0)) break;    // p = 0 to round-off: nothing left to solve
    const double alpha = rz / gpq;
    double it_sums[2] = {0.0, 0.0}, git_sums[2];
    for (int m = 0; m < W * nn; m++) {
      x[m] += alpha * p[m];
      r[m] -= alpha * z[m];
      y[m] += alpha * gp[m];
      z[m] = r[m] * precond[m];
      it_sums[0] += r[m] * z[m];
      it_sums[1] += y[m] * y[m] * precond[m];
    }
    MPI_Allreduce(it_sums, git_sums, 2, MPI_DOUBLE, MPI_SUM, world);
    const double beta = git_sums[0] / rz;
    for (int m = 0; m < W * nn; m++) p[m] = z[m] + beta * p[m];
    rz = git_sums[0];
    scale2 = force_scale + git_sums[1];
    it++;
  }
  last_iterations = it;
  most_iterations = std::max(most_iterations, last_iterations);
  last_residual = (scale2 > 0.0) ? std::sqrt(rz / scale2) : 0.0;
  if (rz > tol2 * scale2) {
    unconverged += 1.0;
    if (!warned && comm->me == 0)
      error->warning(FLERR, "fix floc/resistance: the implicit lubrication solve stopped after "
                     "{} iterations at relative residual {:.3g} (tolerance {:.3g}) at step {}",
                     it, last_residual, pair->solver_tolerance(), update->ntimestep);
    warned = 1;
  }

  // ---- apply: f_lub = -Gamma v' (pairwise, so momentum is conserved); with drag, the exact
  // update of the translation for the total force F + f_lub
  for (int k = 0; k < nn; k++) {
    const int i = net[k];
    const DragFactors df = drag_factors(i);
    double *res = history->resistance(i);
    for (int c = 0; c < 3; c++) {
      const double flub = -y[W * k + c];
      f[i][c] = df.phi * (f[i][c] + flub) - df.loss * v[i][c];
      torque[i][c] += -y[W * k + 3 + c];
      res[c] = flub;
      res[3 + c] = -y[W * k + 3 + c];
    }
  }
  if (vflag_either) tally_virial(vflag);
  for (int i : net) cidx[i] = -1;
}

// out = Gamma * (the vector in full) for the owned atoms of the network.
void FixFlocResistance::gamma_times(std::vector<double> &out)
{
  const int nlocal = atom->nlocal;
  std::fill(out.begin(), out.end(), 0.0);
  double F[3], nxF[3];
  for (const auto &bd : pair->lub_bonds()) {
    bond_resistance(bd, full[bd.a], full[bd.b], F, nxF);
    if (bd.a < nlocal) {
      double *oa = &out[W * cidx[bd.a]];
      for (int d = 0; d < 3; d++) {
        oa[d] += F[d];
        oa[3 + d] -= bd.la * nxF[d];
      }
    }
    if (bd.b < nlocal) {
      double *ob = &out[W * cidx[bd.b]];
      for (int d = 0; d < 3; d++) {
        ob[d] -= F[d];
        ob[3 + d] -= bd.lb * nxF[d];
      }
    }
  }
}

// Virial of the lubrication forces, from the end-of-step velocities v' = v* + delta.
void FixFlocResistance::tally_virial(int /*vflag*/)
{
  const int nlocal = atom->nlocal;
  for (size_t k = 0; k < net.size(); k++)
    for (int c = 0; c < W; c++) full[net[k]][c] = vstar[W * k + c] + x[W * k + c];
  int communicate = 0;
  for (const auto &bd : pair->lub_bonds())
    if (bd.a >= nlocal || bd.b >= nlocal) communicate = 1;
  int any;
  MPI_Allreduce(&communicate, &any, 1, MPI_INT, MPI_MAX, world);
  if (any) {
    comm_mode = COMM_FINAL;
    exchange(W);
  }
  double F[3], nxF[3];
  for (const auto &bd : pair->lub_bonds()) {
    bond_resistance(bd, full[bd.a], full[bd.b], F, nxF);
    // force on a is -F, at separation del = r n
    double del[3], vir[6];
    for (int d = 0; d < 3; d++) del[d] = bd.r * bd.n[d];
    vir[0] = -del[0] * F[0];
    vir[1] = -del[1] * F[1];
    vir[2] = -del[2] * F[2];
    vir[3] = -del[0] * F[1];
    vir[4] = -del[0] * F[2];
    vir[5] = -del[1] * F[2];
    int list[2], n = 0;
    if (bd.a < nlocal) list[n++] = bd.a;
    if (bd.b < nlocal) list[n++] = bd.b;
    v_tally(n, list, 2.0, vir);
  }
}

void FixFlocResistance::exchange(int width)
{
  comm_width = width;
  comm->forward_comm(this, width);
}

/* Rows of full for the ghosts of other ranks (and periodic images). An owned atom outside this
   rank's network (a pair seen on one rank only, by round-off at the range's edge) sends what
   it would hold: its no-lubrication update v* with delta = 0, direction 0. */
int FixFlocResistance::pack_forward_comm(int n, int *list, double *buf, int /*pbc_flag*/,
                                         int * /*pbc*/)
{
  const int nlocal = atom->nlocal;
  int m = 0;
  for (int ii = 0; ii < n; ii++) {
    const int j = list[ii];
    if (j < nlocal && cidx[j] < 0) {
      double vs[W] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
      if (comm_mode != COMM_DIRECTION) {
        const DragFactors df = drag_factors(j);
        const double irot = 0.4 * atom->rmass[j] * atom->radius[j] * atom->radius[j];
        for (int c = 0; c < 3; c++) {
          vs[c] = (df.keep * atom->v[j][c] + atom->f[j][c]) / df.diag;
          vs[3 + c] = atom->omega[j][c] + update->dt * atom->torque[j][c] / irot;
        }
      }
      for (int c = 0; c < comm_width; c++) buf[m++] = (c < W) ? vs[c] : 0.0;
    } else {
      for (int c = 0; c < comm_width; c++) buf[m++] = full[j][c];
    }
  }
  return m;
}

void FixFlocResistance::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int c = 0; c < comm_width; c++) full[i][c] = buf[m++];
}

double FixFlocResistance::compute_vector(int n)
{
  switch (n) {
    case 0: return last_iterations;
    case 1: return most_iterations;
    case 2: return last_pairs;
    case 3: return last_residual;
    case 4: return unconverged;
    case 5: return collisions;
    case 6: return capped;
    case 7: return shortest_steps;
    case 8: return largest_overlap;
    case 9: return fastest_impact;
    default: return 0.0;
  }
}

double FixFlocResistance::memory_usage()
{
  return (double) nmax_full * W * sizeof(double) + 9.0 * dmass.capacity() * sizeof(double) +
      (cidx.capacity() + net.capacity()) * sizeof(int);
}
