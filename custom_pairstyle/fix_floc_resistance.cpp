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
constexpr int PW = 12;  // preconditioner per atom: inverses of its translational and rotational
                        // 3x3 blocks of D + Gamma, symmetric (xx yy zz xy xz yz each)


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

// In place: the symmetric 3x3 matrix s (xx yy zz xy xz yz) plus d on the diagonal, inverted.
inline void invert_shifted_sym3(double *s, double d)
{
  const double a = s[0] + d, b = s[1] + d, c = s[2] + d, xy = s[3], xz = s[4], yz = s[5];
  const double ca = b * c - yz * yz, cb = a * c - xz * xz, cc = a * b - xy * xy;
  const double cxy = xz * yz - c * xy, cxz = xy * yz - b * xz, cyz = xy * xz - a * yz;
  const double inv = 1.0 / (a * ca + xy * cxy + xz * cxz);
  s[0] = ca * inv;
  s[1] = cb * inv;
  s[2] = cc * inv;
  s[3] = cxy * inv;
  s[4] = cxz * inv;
  s[5] = cyz * inv;
}

// out = P^-1 in for one atom's 6 unknowns, pinv its 12 preconditioner entries.
inline void precondition(const double *pinv, const double *in, double *out)
{
  for (int h = 0; h < 2; h++) {
    const double *s = pinv + 6 * h, *u = in + 3 * h;
    double *o = out + 3 * h;
    o[0] = s[0] * u[0] + s[3] * u[1] + s[4] * u[2];
    o[1] = s[3] * u[0] + s[1] * u[1] + s[5] * u[2];
    o[2] = s[4] * u[0] + s[5] * u[1] + s[2] * u[2];
  }
}

// u^T P^-1 u for one atom.
inline double weighted_norm2(const double *pinv, const double *u)
{
  double o[W];
  precondition(pinv, u, o);
  double s = 0.0;
  for (int c = 0; c < W; c++) s += u[c] * o[c];
  return s;
}

/* Resistance of one lubricated pair to the generalised velocities qa, qb (v, omega of its two
   atoms): the relative surface velocity g = v_a - v_b - (la w_a + lb w_b) x n, the resistance
   F = gamma_n (g.n) n + gamma_t g_t (the lubrication force on a is -F) and n x F. */
__attribute__((always_inline)) inline void bond_resistance(const PairFloc::LubBond &bd,
                                                          const double *qa, const double *qb,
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
    comm_width(0), comm_mode(COMM_START), last_iterations(0.0), last_pairs(0.0),
    last_residual(0.0), collisions(0.0), capped(0.0), shortest_steps(0.0),
    fastest_impact(0.0), largest_overlap(0.0), warned(0), cached{0.0, 0.0, 0.0, 0.0, 0.0},
    cached_mass(-1.0), cached_radius(-1.0), cached_dt(-1.0), cached_mu(-1.0)
{
  if (narg != 3) FLOC_ERROR("Illegal fix floc/resistance command: it takes no arguments");
  comm_forward = W;
  vector_flag = 1;
  size_vector = 12;
  global_freq = 1;
  extvector = 0;
  FLOC_FIX_VIRIAL_FLAGS();
  force_reneighbor = 1;        // rebuilds at the steps pair_modify reneighbor asks for
  next_reneighbor = -1;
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
  if (!pair) FLOC_ERROR("fix floc/resistance requires pair_style floc (not hybrid)");
  history = dynamic_cast<FixFlocHistory *>(FlocEngine::fix_by_id(modify, "FLOC_HISTORY"));
  if (!history) FLOC_ERROR("fix floc/resistance: fix FLOC_HISTORY of pair floc is missing");
}

// A run's setup evaluates every force from the full-step velocities; the resistance follows
// (as every velocity-dependent force of LAMMPS does there).
void FixFlocResistance::setup(int vflag)
{
  schedule_reneighbor();
  if (!pair->keep_forces_at_setup()) post_force(vflag);
}

// The next multiple of pair_modify reneighbor's N after this step (a fixed grid of steps,
// the same in a run and in its restarts).
void FixFlocResistance::schedule_reneighbor()
{
  const bigint every = pair->reneighbor_interval();
  next_reneighbor = every > 0 ? (update->ntimestep / every + 1) * every : -1;
}

/* Drag factors of owned atom i for the step (class comment): the diagonal D and the factor D'
   of the old velocity in the system, and for the force that realises v' = e^-h v +
   (1 - e^-h)(F + f_lub)/gamma_d: phi = (1 - e^-h)/h, the weight of F + f_lub, and
   loss = (m/dt)(1 - e^-h), the coefficient of -v. Without drag D = D' = m/dt, phi = 1,
   loss = 0. */
DragFactors FixFlocResistance::drag_factors(int i) const
{
  const double m = atom->rmass[i], rad = atom->radius[i], dt = update->dt, mu = pair->viscosity();
  if (!pair->stokes_drag()) return {m / dt, m / dt, 1.0, 0.0, dt / m};
  // equal spheres share their factors: keep the last atom's
  if (m == cached_mass && rad == cached_radius && dt == cached_dt && mu == cached_mu) return cached;
  const double gamma = FlocForces::stokes_resistance(mu, 2.0 * rad);
  const double h = gamma * dt / m;
  const double lost = -std::expm1(-h);    // 1 - e^-h
  cached = {gamma / lost, gamma / std::expm1(h), lost / h, m * lost / dt, lost / gamma};
  cached_mass = m;
  cached_radius = rad;
  cached_dt = dt;
  cached_mu = mu;
  return cached;
}

void FixFlocResistance::post_force(int vflag)
{
  FLOC_FIX_V_INIT(vflag);
  if (update->ntimestep >= next_reneighbor) schedule_reneighbor();
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const double dt = update->dt;
  double **v = atom->v, **omega = atom->omega, **f = atom->f, **torque = atom->torque;
  double *rmass = atom->rmass, *radius = atom->radius;
  const std::vector<PairFloc::LubBond> &bonds = pair->lub_bonds();

  // ---- sort the lubricated pairs: an isolated pair (neither atom in another lubricated
  // pair; the counts of ghost atoms come from their owners) is solved in closed form; the
  // others form the network of the conjugate-gradient solve (owned atoms in net, compact
  // index cidx). The split is the same for any domain decomposition.
  if ((int) cidx.size() < nall) cidx.resize(nall, -1);
  if ((int) nbond.size() < nall) nbond.resize(nall, 0);
  int ghost_endpoint = 0;
  double own_pairs = 0.0;
  for (const auto &bd : bonds) {
    if (bd.a < nlocal) nbond[bd.a]++;
    else ghost_endpoint = 1;
    if (bd.b < nlocal) nbond[bd.b]++;
    else ghost_endpoint = 1;
    if (bd.a < nlocal) own_pairs += 1.0;    // a pair split over two ranks counted once
  }
  int any[2] = {bonds.empty() ? 0 : 1, ghost_endpoint}, gany[2];
  MPI_Allreduce(any, gany, 2, MPI_INT, MPI_MAX, world);
  const bool communicate = gany[1] > 0;
  if (atom->nmax > nmax_full) {
    nmax_full = atom->nmax;
    memory->destroy(full);
    memory->create(full, nmax_full, W, "floc/resistance:full");
  }
  if (communicate) {
    comm_mode = COMM_COUNT;
    exchange(1);
  }
  net.clear();
  netbonds.clear();
  isolated.clear();
  for (int k = 0; k < (int) bonds.size(); k++) {
    const auto &bd = bonds[k];
    if (bond_count(bd.a) == 1 && bond_count(bd.b) == 1) {
      isolated.push_back(k);
      continue;
    }
    netbonds.push_back(k);
    for (int e : {bd.a, bd.b})
      if (e < nlocal && cidx[e] < 0) {
        cidx[e] = (int) net.size();
        net.push_back(e);
      }
  }
  // the network's bonds with compact indices into [owned network atoms | ghost endpoints]:
  // the matvec then streams through them and gathers from compact, local rows
  const int nn = (int) net.size();
  ghosts.clear();
  netlinks.resize(netbonds.size());
  for (size_t q = 0; q < netbonds.size(); q++) {
    const auto &bd = bonds[netbonds[q]];
    int ends[2] = {bd.a, bd.b}, ci[2];
    for (int s2 = 0; s2 < 2; s2++) {
      const int e = ends[s2];
      if (e >= nlocal && cidx[e] < 0) {    // a ghost endpoint met for the first time
        cidx[e] = nn + (int) ghosts.size();
        ghosts.push_back(e);
      }
      ci[s2] = cidx[e];
    }
    netlinks[q] = {ci[0], ci[1], bd.a < nlocal, bd.b < nlocal};
  }
  const PairFloc::ContactStats &cs = pair->contact_stats();
  double mx[4] = {netbonds.empty() ? 0.0 : 1.0, cs.largest_overlap, -cs.shortest_steps,
                  cs.fastest_impact};
  double sm[3] = {own_pairs, cs.collisions, cs.capped}, gmx[4], gsm[3];
  MPI_Allreduce(mx, gmx, 4, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(sm, gsm, 3, MPI_DOUBLE, MPI_SUM, world);
  const bool solve = gmx[0] > 0.0;
  largest_overlap = gmx[1];
  shortest_steps = -gmx[2];
  fastest_impact = gmx[3];
  last_pairs = gsm[0];
  collisions = gsm[1];
  capped = gsm[2];
  last_iterations = 0.0;
  last_residual = 0.0;

  // ---- right-hand side of the network: no-lubrication update v*; warm start delta_0 =
  // D^-1 f_lub, the lubrication force the atom felt last time it was in the network
  const int ng = (int) ghosts.size();
  for (auto *vec : {&dmass, &vstar, &x, &r, &z, &gp, &y}) vec->resize(W * nn);
  precond.resize(PW * nn);
  p.resize(W * (nn + ng));
  q_start.resize(W * (nn + ng));
  std::fill(precond.begin(), precond.end(), 0.0);
  for (int k = 0; k < nn; k++) {
    const int i = net[k];
    const DragFactors df = drag_factors(i);
    const double irot = 0.4 * rmass[i] * radius[i] * radius[i];    // solid sphere
    const double dt_irot = dt / irot;
    const double *res = history->resistance(i);
    double *q = &vstar[W * k], *d = &dmass[W * k], *other = &z[W * k], *xk = &x[W * k];
    for (int c = 0; c < 3; c++) {
      q[c] = (df.keep * v[i][c] + f[i][c]) * df.inv_diag;
      q[3 + c] = omega[i][c] + dt_irot * torque[i][c];
      d[c] = df.diag;
      d[3 + c] = irot / dt;
      other[c] = f[i][c];          // the other forces, the scale of the stopping test
      other[3 + c] = torque[i][c];
      xk[c] = res[c] * df.inv_diag;
      xk[3 + c] = res[3 + c] * dt_irot;
    }
    for (int c = 0; c < W; c++) q_start[W * k + c] = q[c] + xk[c];    // v* + delta_0
    if (communicate) memcpy(full[i], &q_start[W * k], W * sizeof(double));
  }
  // ghosts: v* + delta_0 of network atoms, v* of the others (pack_forward_comm); sent before
  // any force is changed below
  if (communicate) {
    comm_mode = COMM_START;
    exchange(W);
    gather_ghosts(q_start);
  }

  // ---- isolated pairs, then atoms without lubricated pairs: the exact drag update alone
  solve_isolated_pairs(vflag);
  const bool drag = pair->stokes_drag();
  if (drag)
    for (int i = 0; i < nlocal; i++) {
      if (nbond[i] > 0) continue;
      double *res = history->resistance(i);
      for (int m = 0; m < W; m++) res[m] = 0.0;
      const DragFactors df = drag_factors(i);
      for (int d = 0; d < 3; d++) f[i][d] = df.phi * f[i][d] - df.loss * v[i][d];
    }
  for (const auto &bd : bonds) {
    if (bd.a < nlocal) nbond[bd.a] = 0;
    if (bd.b < nlocal) nbond[bd.b] = 0;
  }
  if (!solve) {
    reset_indices();
    return;
  }

  // first pass: y = Gamma (v* + delta_0) and the block-Jacobi preconditioner P: per atom, the
  // translational and the rotational 3x3 diagonal blocks of D + Gamma (their coupling and the
  // off-diagonal atom blocks left out), stored inverted
  gamma_times(q_start.data(), y, &precond);
  // residual of the warm start r0 = b - (D + Gamma) delta_0 = -Gamma (v* + delta_0) - D delta_0;
  // stop when |r|_P < tol (|F|_P + |f_lub|_P), the P^-1-weighted norms of the residual, the
  // other forces and the lubrication forces
  const int len = W * nn;
  double *__restrict X = x.data(), *__restrict R = r.data(), *__restrict Z = z.data();
  double *__restrict P = p.data(), *__restrict GP = gp.data(), *__restrict Y = y.data();
  double *__restrict PINV = precond.data();
  const double *__restrict DM = dmass.data();
  double rz = 0.0, force_scale = 0.0, lub_scale = 0.0;
  for (int k = 0; k < nn; k++) {
    double *pk = PINV + PW * k;
    invert_shifted_sym3(pk, DM[W * k]);
    invert_shifted_sym3(pk + 6, DM[W * k + 3]);
    for (int c = 0; c < W; c++) R[W * k + c] = -Y[W * k + c] - DM[W * k + c] * X[W * k + c];
    precondition(pk, R + W * k, P + W * k);
    for (int c = 0; c < W; c++) rz += R[W * k + c] * P[W * k + c];
    force_scale += weighted_norm2(pk, Z + W * k);
    lub_scale += weighted_norm2(pk, Y + W * k);
  }
  double sums[3] = {rz, force_scale, lub_scale}, gsums[3];
  MPI_Allreduce(sums, gsums, 3, MPI_DOUBLE, MPI_SUM, world);
  rz = gsums[0];
  force_scale = gsums[1];
  double scale2 = force_scale + gsums[2];

  // ---- preconditioned conjugate gradients on (D + Gamma) delta = -Gamma v*
  const double tol2 = pair->solver_tolerance() * pair->solver_tolerance();
  int it = 0;
  bool exhausted = false;    // the search direction vanished to round-off: solved
  // full: what the ghosts of other ranks receive (only when some pair has a ghost endpoint)
  if (communicate)
    for (int k = 0; k < nn; k++) memcpy(full[net[k]], P + W * k, W * sizeof(double));
  while (rz > tol2 * scale2 && it < MAX_ITERATIONS) {
    if (communicate) {
      comm_mode = COMM_DIRECTION;
      exchange(W);
      gather_ghosts(p);
    }
    gamma_times(p.data(), gp);
    double pq = 0.0;    // never address-taken, so that it stays in a register
#pragma omp simd reduction(+ : pq)
    for (int m = 0; m < len; m++) {
      Z[m] = DM[m] * P[m] + GP[m];             // q = (D + Gamma) p, held in z
      pq += P[m] * Z[m];
    }
    double send = pq, gpq;
    MPI_Allreduce(&send, &gpq, 1, MPI_DOUBLE, MPI_SUM, world);
    if (!(gpq > 0.0)) {         // p = 0 to round-off (velocities decayed to nothing)
      exhausted = true;
      break;
    }
    const double alpha = rz / gpq;
#pragma omp simd
    for (int m = 0; m < len; m++) {
      X[m] += alpha * P[m];
      R[m] -= alpha * Z[m];
      Y[m] += alpha * GP[m];
    }
    double rz_new = 0.0, yy = 0.0;
    for (int k = 0; k < nn; k++) {
      precondition(PINV + PW * k, R + W * k, Z + W * k);
      for (int c = 0; c < W; c++) rz_new += R[W * k + c] * Z[W * k + c];
      yy += weighted_norm2(PINV + PW * k, Y + W * k);
    }
    double it_sums[2] = {rz_new, yy}, git_sums[2];
    MPI_Allreduce(it_sums, git_sums, 2, MPI_DOUBLE, MPI_SUM, world);
    const double beta = git_sums[0] / rz;
#pragma omp simd
    for (int m = 0; m < len; m++) P[m] = Z[m] + beta * P[m];
    if (communicate)
      for (int k = 0; k < nn; k++) memcpy(full[net[k]], P + W * k, W * sizeof(double));
    rz = git_sums[0];
    scale2 = force_scale + git_sums[1];
    it++;
  }
  last_iterations = it;
  PairFloc::SolverStats &totals = pair->solver_stats();
  totals.most_iterations = std::max(totals.most_iterations, last_iterations);
  totals.total_iterations += it;
  totals.solves += 1.0;
  last_residual = (scale2 > 0.0) ? std::sqrt(rz / scale2) : 0.0;
  if (rz > tol2 * scale2 && !exhausted) {
    totals.unconverged += 1.0;
    if (!warned && comm->me == 0)
      FLOC_WARNING("fix floc/resistance: the implicit lubrication solve stopped after "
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
  if (FLOC_FIX_VFLAG_EITHER) tally_virial(communicate);
  reset_indices();
}

// Ghost rows of full (just communicated) into the ghost part of a compact vector.
void FixFlocResistance::gather_ghosts(std::vector<double> &v)
{
  const int nn = (int) net.size();
  for (size_t g = 0; g < ghosts.size(); g++)
    memcpy(&v[W * (nn + g)], full[ghosts[g]], W * sizeof(double));
}

void FixFlocResistance::reset_indices()
{
  for (int i : net) cidx[i] = -1;
  for (int i : ghosts) cidx[i] = -1;
}

// out = Gamma q for the owned atoms of the network, q compact ([owned network atoms | ghost
// endpoints], 6 per atom); with diag, also accumulate the translational and rotational 3x3
// diagonal blocks of Gamma into it (PW per atom).
void FixFlocResistance::gamma_times(const double *q, std::vector<double> &out,
                                    std::vector<double> *diag)
{
  std::fill(out.begin(), out.end(), 0.0);
  double *__restrict o = out.data();
  double *__restrict dg = diag ? diag->data() : nullptr;
  const std::vector<PairFloc::LubBond> &bonds = pair->lub_bonds();
  double F[3], nxF[3];
  for (size_t k = 0; k < netbonds.size(); k++) {
    const auto &bd = bonds[netbonds[k]];
    const NetLink &ln = netlinks[k];
    bond_resistance(bd, q + W * ln.a, q + W * ln.b, F, nxF);
    if (ln.own_a) {
      double *oa = o + W * ln.a;
      for (int d = 0; d < 3; d++) {
        oa[d] += F[d];
        oa[3 + d] -= bd.la * nxF[d];
      }
    }
    if (ln.own_b) {
      double *ob = o + W * ln.b;
      for (int d = 0; d < 3; d++) {
        ob[d] -= F[d];
        ob[3 + d] -= bd.lb * nxF[d];
      }
    }
    if (!dg) continue;
    // diagonal blocks: gamma_t + (gamma_n - gamma_t) n n^T (translation), l^2 gamma_t
    // (1 - n n^T) (rotation)
    const double *n = bd.n, g = bd.gamma_n - bd.gamma_t;
    const double nn6[6] = {n[0] * n[0], n[1] * n[1], n[2] * n[2],
                           n[0] * n[1], n[0] * n[2], n[1] * n[2]};
    for (int side = 0; side < 2; side++) {
      if (!(side ? ln.own_b : ln.own_a)) continue;
      const double l = side ? bd.lb : bd.la, rot = l * l * bd.gamma_t;
      double *de = dg + PW * (side ? ln.b : ln.a);
      for (int c = 0; c < 6; c++) {
        const double unit = c < 3 ? 1.0 : 0.0;
        de[c] += unit * bd.gamma_t + g * nn6[c];
        de[6 + c] += rot * (unit - nn6[c]);
      }
    }
  }
}

// Lubricated pairs of atom i: counted for owned atoms, sent by the owner for ghosts (in the
// first column of full, before anything else is written there).
int FixFlocResistance::bond_count(int i) const
{
  return i < atom->nlocal ? nbond[i] : static_cast<int>(full[i][0]);
}

// Virial of the lubrication forces, from the end-of-step velocities v' = v* + delta.
void FixFlocResistance::tally_virial(bool communicate)
{
  for (size_t k = 0; k < net.size(); k++)
    for (int c = 0; c < W; c++) q_start[W * k + c] = vstar[W * k + c] + x[W * k + c];
  if (communicate) {    // the same decision on every rank (post_force reduced it)
    for (size_t k = 0; k < net.size(); k++)
      memcpy(full[net[k]], &q_start[W * k], W * sizeof(double));
    comm_mode = COMM_FINAL;
    exchange(W);
    gather_ghosts(q_start);
  }
  const std::vector<PairFloc::LubBond> &bonds = pair->lub_bonds();
  double F[3], nxF[3];
  for (size_t q = 0; q < netbonds.size(); q++) {
    const auto &bd = bonds[netbonds[q]];
    bond_resistance(bd, &q_start[W * netlinks[q].a], &q_start[W * netlinks[q].b], F, nxF);
    tally_pair_virial(bd.r, bd.n, bd.a, bd.b, F);
  }
}

/* Pairs that are the only lubricated pair of both their atoms: (D + Gamma) v' = D v* in
   closed form. With B the pair's relative surface velocity, the Woodbury identity gives the
   resistance F = S^-1 B v*, S = G^-1 + B D^-1 B^T = n n^T (1/gamma_n + alpha) + (1 - n n^T)
   (1/gamma_t + alpha + beta), alpha = 1/D_a + 1/D_b, beta = l_a^2 dt/I_a + l_b^2 dt/I_b; the
   atoms get -B^T F. The same solution as the network's, in a few operations. */
void FixFlocResistance::solve_isolated_pairs(int vflag)
{
  const std::vector<PairFloc::LubBond> &bonds = pair->lub_bonds();
  const double dt = update->dt;
  double **v = atom->v, **omega = atom->omega, **f = atom->f, **torque = atom->torque;
  double *rmass = atom->rmass, *radius = atom->radius;
  const int nlocal = atom->nlocal;
  for (int k : isolated) {
    const auto &bd = bonds[k];
    const int ends[2] = {bd.a, bd.b};
    DragFactors df[2];
    double q[2][W], drot[2];
    for (int s = 0; s < 2; s++) {
      const int i = ends[s];
      df[s] = drag_factors(i);    // a ghost's from its own mass and radius, as its owner's
      const double irot = 0.4 * rmass[i] * radius[i] * radius[i];
      drot[s] = irot / dt;
      if (i >= nlocal) {          // v* sent by the owner
        for (int c = 0; c < W; c++) q[s][c] = full[i][c];
        continue;
      }
      for (int c = 0; c < 3; c++) {
        q[s][c] = (df[s].keep * v[i][c] + f[i][c]) * df[s].inv_diag;
        q[s][3 + c] = omega[i][c] + (dt / irot) * torque[i][c];
      }
    }
    const double *n = bd.n;
    double dv[3], w[3], wxn[3], gt[3];
    for (int d = 0; d < 3; d++) {
      dv[d] = q[0][d] - q[1][d];
      w[d] = bd.la * q[0][3 + d] + bd.lb * q[1][3 + d];
    }
    cross3(w, n, wxn);
    const double gn = dot3(dv, n);
    const double alpha = df[0].inv_diag + df[1].inv_diag;
    const double beta = bd.la * bd.la / drot[0] + bd.lb * bd.lb / drot[1];
    const double cn = 1.0 / (1.0 / bd.gamma_n + alpha);
    const double ct = bd.gamma_t > 0.0 ? 1.0 / (1.0 / bd.gamma_t + alpha + beta) : 0.0;
    double F[3], nxF[3];
    for (int d = 0; d < 3; d++) {
      gt[d] = dv[d] - gn * n[d] - wxn[d];
      F[d] = cn * gn * n[d] + ct * gt[d];
    }
    cross3(n, F, nxF);
    for (int s = 0; s < 2; s++) {
      const int i = ends[s];
      if (i >= nlocal) continue;          // applied by the owner
      const double sign = s ? 1.0 : -1.0, l = s ? bd.lb : bd.la;
      double *res = history->resistance(i);
      for (int c = 0; c < 3; c++) {
        const double flub = sign * F[c];
        f[i][c] = df[s].phi * (f[i][c] + flub) - df[s].loss * v[i][c];
        res[c] = flub;
        res[3 + c] = l * nxF[c];
        torque[i][c] += res[3 + c];
      }
    }
    if (FLOC_FIX_VFLAG_EITHER) tally_pair_virial(bd.r, bd.n, bd.a, bd.b, F);
  }
}

// Virial of one lubricated pair of atoms a, b whose force on a is -F (separation r n, n
// from b to a), tallied for its owned atoms.
void FixFlocResistance::tally_pair_virial(double r, const double *n, int a, int b,
                                          const double *F)
{
  const double del[3] = {r * n[0], r * n[1], r * n[2]};
  double vir[6] = {-del[0] * F[0], -del[1] * F[1], -del[2] * F[2],
                   -del[0] * F[1], -del[0] * F[2], -del[1] * F[2]};
  int list[2], nown = 0;
  for (int e : {a, b})
    if (e < atom->nlocal) list[nown++] = e;
  v_tally(nown, list, 2.0, vir);
}

void FixFlocResistance::exchange(int width)
{
  comm_width = width;
  FlocEngine::forward_comm(comm, this, width);
}

/* Rows of full for the ghosts of other ranks (and periodic images). An owned atom outside this
   rank's network (a pair seen on one rank only, by round-off at the range's edge) sends what
   it would hold: its no-lubrication update v* with delta = 0, direction 0. */
int FixFlocResistance::FLOC_PACK_FORWARD_COMM(int n, int *list, double *buf, int /*pbc_flag*/,
                                         int * /*pbc*/)
{
  const int nlocal = atom->nlocal;
  int m = 0;
  if (comm_mode == COMM_COUNT) {
    for (int ii = 0; ii < n; ii++) buf[m++] = bond_count(list[ii]);
    return m;
  }
  for (int ii = 0; ii < n; ii++) {
    const int j = list[ii];
    if (j < nlocal && cidx[j] < 0) {
      double vs[W] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
      if (comm_mode != COMM_DIRECTION) {
        const DragFactors df = drag_factors(j);
        const double irot = 0.4 * atom->rmass[j] * atom->radius[j] * atom->radius[j];
        for (int c = 0; c < 3; c++) {
          vs[c] = (df.keep * atom->v[j][c] + atom->f[j][c]) * df.inv_diag;
          vs[3 + c] = atom->omega[j][c] + (update->dt / irot) * atom->torque[j][c];
        }
      }
      for (int c = 0; c < comm_width; c++) buf[m++] = (c < W) ? vs[c] : 0.0;
    } else {
      for (int c = 0; c < comm_width; c++) buf[m++] = full[j][c];
    }
  }
  return m;
}

void FixFlocResistance::FLOC_UNPACK_FORWARD_COMM(int n, int first, double *buf)
{
  int m = 0;
  if (comm_mode == COMM_COUNT) {
    for (int i = first; i < first + n; i++) full[i][0] = buf[m++];
    return;
  }
  for (int i = first; i < first + n; i++)
    for (int c = 0; c < comm_width; c++) full[i][c] = buf[m++];
}

double FixFlocResistance::compute_vector(int n)
{
  switch (n) {
    case 0: return last_iterations;
    case 1: return pair ? pair->solver_stats().most_iterations : 0.0;
    case 2: return last_pairs;
    case 3: return last_residual;
    case 4: return pair ? pair->solver_stats().unconverged : 0.0;
    case 5: return collisions;
    case 6: return capped;
    case 7: return shortest_steps;
    case 8: return largest_overlap;
    case 9: return fastest_impact;
    case 10: return pair ? pair->solver_stats().total_iterations : 0.0;
    case 11: return pair ? pair->solver_stats().solves : 0.0;
    default: return 0.0;
  }
}

double FixFlocResistance::memory_usage()
{
  return (double) nmax_full * W * sizeof(double) + 9.0 * dmass.capacity() * sizeof(double) +
      (cidx.capacity() + net.capacity()) * sizeof(int);
}
