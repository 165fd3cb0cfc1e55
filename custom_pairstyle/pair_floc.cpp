#include "pair_floc.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_floc_history.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FlocForces;

static inline double dot3(const double *a, const double *b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void cross3(const double *a, const double *b, double *c)
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

static const char *HISTORY_ID = "FLOC_HISTORY";

PairFloc::PairFloc(LAMMPS *lmp) :
    Pair(lmp), mu(-1.0), t_c(-1.0), e_dry(0.97), friction(0.15), zmin_frac(0.0015),
    hco_frac(0.05), hlub_frac(0.1), lub_mode(LUB_STABLE), lub_tangential(1), rayfit{0.0, 0.0},
    kt_per_mass(0.0), dt_per_mass(0.0),
    co(nullptr), maxrad(nullptr), history(nullptr), nmax_comm(0), atom_load(nullptr),
    atom_bound(nullptr), comm_array(nullptr)
{
  single_enable = 1;
  restartinfo = 1;
  comm_forward = 1;
  no_virial_fdotr_compute = 1;    // forces go to owned atoms only: tally the virial per pair
}

PairFloc::~PairFloc()
{
  if (copymode) return;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(co);
    memory->destroy(maxrad);
  }
  memory->destroy(atom_load);
  memory->destroy(atom_bound);
  if (modify->get_fix_by_id(HISTORY_ID)) modify->delete_fix(HISTORY_ID);
}

void PairFloc::allocate()
{
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(co, n, n, "pair:co");
  memory->create(maxrad, n, "pair:maxrad");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) setflag[i][j] = 0;
}

/* pair_style floc mu <mu> tc <T_c> [edry e] [friction mu_c] [zmin f] [hco f] [hlub f]
                    [lubrication stable|explicit|off] [lubtangential yes|no] */
void PairFloc::settings(int narg, char **arg)
{
  mu = t_c = -1.0;
  for (int iarg = 0; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg) error->all(FLERR, "Pair style floc: keyword '{}' needs a value", key);
    const char *val = arg[iarg + 1];
    auto number = [&]() { return utils::numeric(FLERR, val, false, lmp); };
    if (key == "mu") mu = number();
    else if (key == "tc") t_c = number();
    else if (key == "edry") e_dry = number();
    else if (key == "friction") friction = number();
    else if (key == "zmin") zmin_frac = number();
    else if (key == "hco") hco_frac = number();
    else if (key == "hlub") hlub_frac = number();
    else if (key == "lubrication") {
      const std::string m = val;
      if (m == "stable") lub_mode = LUB_STABLE;
      else if (m == "explicit") lub_mode = LUB_EXPLICIT;
      else if (m == "off") lub_mode = LUB_OFF;
      else error->all(FLERR, "Pair style floc: lubrication must be stable, explicit or off, not '{}'", m);
    } else if (key == "lubtangential") {
      lub_tangential = utils::logical(FLERR, val, false, lmp);
    } else
      error->all(FLERR, "Pair style floc: unknown keyword '{}' (known: mu tc edry friction zmin "
                 "hco hlub lubrication lubtangential)", key);
  }
  if (mu < 0.0) error->all(FLERR, "Pair style floc: keyword 'mu' (fluid viscosity, >= 0) is required");
  if (t_c <= 0.0) error->all(FLERR, "Pair style floc: keyword 'tc' (contact duration, > 0) is required");
  if (e_dry <= 0.0 || e_dry > 1.0) error->all(FLERR, "Pair style floc: edry must be in (0, 1], got {}", e_dry);
  if (friction < 0.0) error->all(FLERR, "Pair style floc: friction must be >= 0, got {}", friction);
  if (hco_frac <= 0.0) error->all(FLERR, "Pair style floc: hco must be > 0, got {}", hco_frac);
  if (zmin_frac <= 0.0 || zmin_frac >= hco_frac)
    error->all(FLERR, "Pair style floc: zmin must satisfy 0 < zmin < hco, got zmin {} hco {}", zmin_frac, hco_frac);
  // the logarithmic shear resistance ln((a1+a2)/(2 gap)) must stay positive inside the range
  if (hlub_frac <= zmin_frac || hlub_frac >= 0.5)
    error->all(FLERR, "Pair style floc: hlub must satisfy zmin < hlub < 0.5, got {}", hlub_frac);
  rayfit = ray_fit(e_dry);
  tangential_coefficients(1.0, t_c, e_dry, kt_per_mass, dt_per_mass);
}

// pair_coeff I J Co
void PairFloc::coeff(int narg, char **arg)
{
  if (narg != 3) error->all(FLERR, "Pair coeff for floc takes exactly one value: pair_coeff I J Co");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  const double co_one = utils::numeric(FLERR, arg[2], false, lmp);
  if (co_one < 0.0) error->all(FLERR, "Pair coeff for floc: cohesive number Co must be >= 0, got {}", co_one);
  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = std::max(jlo, i); j <= jhi; j++) {
      co[i][j] = co_one;
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients");
}

void PairFloc::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "Pair style floc requires atom_style sphere (per-atom radius, mass, omega, torque)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Pair style floc requires ghost atoms to store velocities: use 'comm_modify vel yes'");
  if (mu < 0.0) error->all(FLERR, "Pair style floc: pair_style settings are missing");

  // half list with newton off: pairs across ranks are evaluated on both (see pair_floc.h)
  neighbor->add_request(this, NeighConst::REQ_NEWTON_OFF);

  history = dynamic_cast<FixFlocHistory *>(modify->get_fix_by_id(HISTORY_ID));
  if (!history)
    history = dynamic_cast<FixFlocHistory *>(modify->add_fix(std::string(HISTORY_ID) + " all floc/history"));
  if (!history) error->all(FLERR, "Pair style floc: could not create its fix floc/history");

  // largest radius per type: the interaction range beyond contact is a fraction of the mean
  // diameter, so the type cutoff is (Rmax_i + Rmax_j)(1 + max(hco, hlub))
  const int ntypes = atom->ntypes;
  std::vector<double> local(ntypes + 1, 0.0);
  for (int i = 0; i < atom->nlocal; i++)
    local[atom->type[i]] = std::max(local[atom->type[i]], atom->radius[i]);
  MPI_Allreduce(local.data(), maxrad, ntypes + 1, MPI_DOUBLE, MPI_MAX, world);

  if (update->dt > 0.0 && t_c < 10.0 * update->dt && comm->me == 0)
    error->warning(FLERR, "Pair style floc: contact duration tc = {} is resolved by only {:.1f} "
                   "time steps (fewer than 10): collisions will be inaccurate", t_c, t_c / update->dt);
}

double PairFloc::init_one(int i, int j)
{
  if (setflag[i][j] == 0)
    error->all(FLERR, "Pair style floc: pair_coeff {} {} (cohesive number Co) is not set", i, j);
  co[j][i] = co[i][j];
  return (maxrad[i] + maxrad[j]) * (1.0 + std::max(hco_frac, hlub_frac));
}

double PairFloc::inertia(int i) const
{
  return 0.4 * atom->rmass[i] * atom->radius[i] * atom->radius[i];    // solid sphere, as fix nve/sphere
}

void PairFloc::grow_atom_arrays()
{
  if (atom->nmax <= nmax_comm) return;
  nmax_comm = atom->nmax;
  memory->destroy(atom_load);
  memory->destroy(atom_bound);
  memory->create(atom_load, nmax_comm, "pair:atom_load");
  memory->create(atom_bound, nmax_comm, "pair:atom_bound");
}

/* Relative velocity of the surfaces of a and b at the contact (or gap) point, whose lever
   arms are la and lb: g = v_a - v_b - (la omega_a + lb omega_b) x n. Returns its normal
   component g.n (< 0 approaching) and stores the tangential part in gt. */
double PairFloc::surface_velocity(int a, int b, const double *n, double la, double lb,
                                  double *gt) const
{
  double **v = atom->v, **omega = atom->omega;
  double vrel[3], w[3], wxn[3];
  for (int d = 0; d < 3; d++) {
    vrel[d] = v[a][d] - v[b][d];
    w[d] = la * omega[a][d] + lb * omega[b][d];
  }
  cross3(w, n, wxn);
  const double vn = dot3(vrel, n);
  for (int d = 0; d < 3; d++) gt[d] = vrel[d] - wxn[d] - vn * n[d];
  return vn;
}

/* Force F on a (and -F on b), with the torques of its tangential part ft acting at the
   contact point: lever arms la + lb = r keep angular momentum exactly conserved. */
void PairFloc::apply_pair_force(int a, int b, int nlocal, const double *fa, const double *n,
                                double la, double lb, const double *ft)
{
  double **f = atom->f;
  double **torque = atom->torque;
  double nxft[3];
  cross3(n, ft, nxft);
  if (a < nlocal) {
    for (int d = 0; d < 3; d++) {
      f[a][d] += fa[d];
      torque[a][d] -= la * nxft[d];
    }
  }
  if (b < nlocal) {
    for (int d = 0; d < 3; d++) {
      f[b][d] -= fa[d];
      torque[b][d] -= lb * nxft[d];
    }
  }
}

/* Contact (zeta < 0), Biegert et al. (2017): normal Hertz spring + dashpot with k_n, d_n set at
   the first overlap from the impact velocity; tangential linear spring-dashpot on the
   accumulated tangential displacement, capped by Coulomb friction. Returns the normal force fn
   on a along n (> 0 repulsive) and the tangential force ft on a. */
void PairFloc::contact(int a, int b, int nlocal, const double *n, double r, double zeta,
                       double &fn, double *ft, double &energy)
{
  double *radius = atom->radius, *rmass = atom->rmass;
  tagint *tag = atom->tag;
  const double radsum = radius[a] + radius[b];
  const double la = radius[a] * r / radsum, lb = radius[b] * r / radsum;
  const double meff = rmass[a] * rmass[b] / (rmass[a] + rmass[b]);
  const double delta = -zeta;

  double gt[3];
  const double vn = surface_velocity(a, b, n, la, lb, gt);

  double *ha = (a < nlocal) ? history->find(a, tag[b]) : nullptr;
  double *hb = (b < nlocal) ? history->find(b, tag[a]) : nullptr;
  if (!ha && !hb) {
    // first overlap: calibrate with the impact velocity, floored for slow contacts
    // (Biegert eq. 23) and, as a safeguard for pairs created overlapping at rest, at the
    // speed pi delta / T_c that resolves the present overlap within one contact time
    const double rho = (rmass[a] + rmass[b]) /
        (4.0 / 3.0 * PI * (std::pow(radius[a], 3) + std::pow(radius[b], 3)));
    const double u_floor = std::max(impact_velocity_floor(mu, rho, radsum), PI * delta / t_c);
    const double u_in = std::max(-vn, u_floor);
    double kn, dn;
    hertz_coefficients(rayfit, meff, u_in, t_c, kn, dn);
    if (a < nlocal) ha = history->add(a, tag[b]);
    if (b < nlocal) hb = history->add(b, tag[a]);
    for (double *h : {ha, hb})
      if (h) {
        h[FixFlocHistory::KN] = kn;
        h[FixFlocHistory::DN] = dn;
      }
  }
  const double *h = ha ? ha : hb;
  const double kn = h[FixFlocHistory::KN], dn = h[FixFlocHistory::DN];
  double zt[3];
  for (int d = 0; d < 3; d++) zt[d] = ha ? ha[FixFlocHistory::ZT + d] : -hb[FixFlocHistory::ZT + d];

  fn = kn * delta * std::sqrt(delta) - dn * vn;

  // tangential spring: rotate the stored displacement onto the current tangent plane
  // (keeping its length), then accumulate the tangential surface velocity over the step
  const double mag_old = std::sqrt(dot3(zt, zt));
  const double zn = dot3(zt, n);
  for (int d = 0; d < 3; d++) zt[d] -= zn * n[d];
  const double mag_new = std::sqrt(dot3(zt, zt));
  if (mag_new > 0.0)
    for (int d = 0; d < 3; d++) zt[d] *= mag_old / mag_new;
  // the force evaluation of a run's setup repeats the last step's: accumulate nothing then
  const double dt = update->setupflag ? 0.0 : update->dt;
  for (int d = 0; d < 3; d++) zt[d] += gt[d] * dt;

  const double kt = kt_per_mass * meff, dt_damp = dt_per_mass * meff;
  for (int d = 0; d < 3; d++) ft[d] = -kt * zt[d] - dt_damp * gt[d];
  const double ftmag = std::sqrt(dot3(ft, ft));
  const double cap = friction * std::fabs(fn);
  if (ftmag > cap) {
    // Coulomb sliding: cap the force, reset the spring so that spring + dashpot = cap
    const double scale = (ftmag > 0.0) ? cap / ftmag : 0.0;
    for (int d = 0; d < 3; d++) {
      ft[d] *= scale;
      zt[d] = -(ft[d] + dt_damp * gt[d]) / kt;
    }
  }
  for (int d = 0; d < 3; d++) {
    if (ha) ha[FixFlocHistory::ZT + d] = zt[d];
    if (hb) hb[FixFlocHistory::ZT + d] = -zt[d];
  }
  energy += 0.4 * kn * delta * delta * std::sqrt(delta) + 0.5 * kt * dot3(zt, zt);
}

void PairFloc::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  double **x = atom->x;
  double *radius = atom->radius, *rmass = atom->rmass;
  tagint *tag = atom->tag;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const double dt = update->dt;
  const double range_frac = std::max(hco_frac, hlub_frac);
  lubpairs.clear();

  const int inum = list->inum;
  int *ilist = list->ilist, *numneigh = list->numneigh, **firstneigh = list->firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      // evaluate in tag order so that both ranks holding this pair compute identical numbers
      int a = i, b = j;
      if (tag[j] < tag[i]) std::swap(a, b);

      const double del[3] = {x[a][0] - x[b][0], x[a][1] - x[b][1], x[a][2] - x[b][2]};
      const double rsq = dot3(del, del);
      const double radsum = radius[a] + radius[b];    // = mean diameter (D_a + D_b)/2
      const double rcut = radsum * (1.0 + range_frac);
      if (rsq >= rcut * rcut) continue;
      const double r = std::sqrt(rsq);
      const double zeta = r - radsum;
      const double n[3] = {del[0] / r, del[1] / r, del[2] / r};

      double fn = 0.0, ft[3] = {0.0, 0.0, 0.0}, energy = 0.0;
      if (zeta < 0.0) contact(a, b, nlocal, n, r, zeta, fn, ft, energy);

      // cohesion, the paper's F_coh (Vowinckel et al. 2019): attraction, so negative fn
      const double cij = co[type[a]][type[b]];
      if (cij > 0.0) {
        fn -= cohesion(zeta, zmin_frac * radsum, hco_frac * radsum, cij);
        if (eflag) energy += cohesion_energy(zeta, zmin_frac * radsum, hco_frac * radsum, cij);
      }

      // lubrication (Cox 1967; Jeffrey & Onishi 1984) between zero gap and hlub, the gap
      // held at zmin below the roughness, switched off in contact
      if (lub_mode != LUB_OFF && mu > 0.0 && zeta > 0.0 && zeta <= hlub_frac * radsum) {
        const double gap = std::max(zeta, zmin_frac * radsum);
        const double la = radius[a] * r / radsum, lb = radius[b] * r / radsum;
        double gt[3];
        const double vn = surface_velocity(a, b, n, la, lb, gt);
        const double reff = radius[a] * radius[b] / radsum;
        const double gamma_n = squeeze_resistance(mu, reff, gap);
        const double gamma_t = lub_tangential ? shear_resistance(mu, radius[a], radius[b], gap) : 0.0;
        if (lub_mode == LUB_EXPLICIT) {
          fn -= gamma_n * vn;
          for (int d = 0; d < 3; d++) ft[d] -= gamma_t * gt[d];
        } else {
          LubPair p;
          p.a = a;
          p.b = b;
          for (int d = 0; d < 3; d++) {
            p.n[d] = n[d];
            p.gt[d] = gt[d];
          }
          p.la = la;
          p.lb = lb;
          p.vn = vn;
          const double ia = 1.0 / rmass[a], ib = 1.0 / rmass[b];
          const double ta = ia + la * la / inertia(a), tb = ib + lb * lb / inertia(b);
          p.mn = 1.0 / (ia + ib);
          p.mt = 1.0 / (ta + tb);
          p.cn = exact_decay_fraction(gamma_n, dt, p.mn);
          p.ct = exact_decay_fraction(gamma_t, dt, p.mt);
          // constraint shares: normal (1/m_a)/(1/m_a + 1/m_b), tangential with rotation
          p.qa_n = std::sqrt(p.cn * ia * p.mn);
          p.qb_n = std::sqrt(p.cn * ib * p.mn);
          p.qa_t = std::sqrt(p.ct * ta * p.mt);
          p.qb_t = std::sqrt(p.ct * tb * p.mt);
          p.own_a = p.qa_n + 2.0 * p.qa_t;    // one normal and two tangential constraints
          p.own_b = p.qb_n + 2.0 * p.qb_t;
          lubpairs.push_back(p);
        }
      }

      if (fn == 0.0 && ft[0] == 0.0 && ft[1] == 0.0 && ft[2] == 0.0 && energy == 0.0) continue;
      double fa[3];
      for (int d = 0; d < 3; d++) fa[d] = fn * n[d] + ft[d];
      const double la = radius[a] * r / radsum, lb = radius[b] * r / radsum;
      apply_pair_force(a, b, nlocal, fa, n, la, lb, ft);
      if (evflag) ev_tally_xyz(a, b, nlocal, 0, energy, 0.0, fa[0], fa[1], fa[2], del[0], del[1], del[2]);
    }
  }

  // contacts of owned atoms that were not visited in contact this time have ended
  history->prune_unmarked(nlocal);
  if (lub_mode == LUB_STABLE && mu > 0.0) add_lubrication_stable(nlocal);
}

/* Stable lubrication. Each pair p removes, in one step dt, the fraction c_p = 1 - exp(-gamma dt/m)
   of its normal and tangential relative surface velocity: the exact decay for an isolated pair,
   stable for any gamma dt/m. A particle with several close neighbours would receive several
   such corrections at once; in the linearised velocity update v <- (I - sum_p c_p P_p) v (P_p the
   mass-weighted projections on the pair's constraints) the largest eigenvalue can then exceed 2
   (unstable) or 1 (velocity reversal). The Gershgorin bound of the constraint Gram matrix,
   B_p = c_p + sum over constraints q sharing an atom with p of sqrt(c_p c_q s_p s_q) (s the
   atom's share of the constraint's inverse mass), is evaluated from per-atom sums; scaling
   every pair by 1 / max(1, largest B around its two atoms) bounds the eigenvalues by 1, so the
   lubrication can only remove kinetic energy and never reverses a relative velocity, while
   isolated pairs keep the exact exponential decay. Two forward communications give ghost
   atoms the owners' sums, so both ranks holding a pair apply the same scaling. */
void PairFloc::add_lubrication_stable(int nlocal)
{
  const int nall = nlocal + atom->nghost;
  grow_atom_arrays();
  for (int i = 0; i < nall; i++) atom_load[i] = atom_bound[i] = 0.0;

  for (const LubPair &p : lubpairs) {
    atom_load[p.a] += p.own_a;
    atom_load[p.b] += p.own_b;
  }
  comm_array = atom_load;
  comm->forward_comm(this);

  for (const LubPair &p : lubpairs) {
    const double other_a = std::max(0.0, atom_load[p.a] - p.own_a);
    const double other_b = std::max(0.0, atom_load[p.b] - p.own_b);
    const double bn = p.cn + p.qa_n * other_a + p.qb_n * other_b;
    const double bt = p.ct + p.qa_t * other_a + p.qb_t * other_b;
    const double bound = std::max(bn, bt);
    atom_bound[p.a] = std::max(atom_bound[p.a], bound);
    atom_bound[p.b] = std::max(atom_bound[p.b], bound);
  }
  comm_array = atom_bound;
  comm->forward_comm(this);

  double **x = atom->x;
  const double dt = update->dt;
  for (const LubPair &p : lubpairs) {
    const double s = 1.0 / std::max(1.0, std::max(atom_bound[p.a], atom_bound[p.b]));
    const double fn = -s * p.cn * p.mn * p.vn / dt;
    double ft[3], fa[3];
    for (int d = 0; d < 3; d++) {
      ft[d] = -s * p.ct * p.mt * p.gt[d] / dt;
      fa[d] = fn * p.n[d] + ft[d];
    }
    apply_pair_force(p.a, p.b, nlocal, fa, p.n, p.la, p.lb, ft);
    if (evflag) {
      const double del[3] = {x[p.a][0] - x[p.b][0], x[p.a][1] - x[p.b][1], x[p.a][2] - x[p.b][2]};
      ev_tally_xyz(p.a, p.b, nlocal, 0, 0.0, 0.0, fa[0], fa[1], fa[2], del[0], del[1], del[2]);
    }
  }
}

int PairFloc::pack_forward_comm(int n, int *list_, double *buf, int /*pbc_flag*/, int * /*pbc*/)
{
  for (int i = 0; i < n; i++) buf[i] = comm_array[list_[i]];
  return n;
}

void PairFloc::unpack_forward_comm(int n, int first, double *buf)
{
  for (int i = 0; i < n; i++) comm_array[first + i] = buf[i];
}

/* Normal interaction of one pair for compute pair/local: fforce such that the force on i is
   del * fforce (contact with its stored calibration, cohesion, explicit normal lubrication),
   and the conservative energy (Hertz + cohesion). Tangential forces are not included. */
double PairFloc::single(int i, int j, int itype, int jtype, double rsq, double /*factor_coul*/,
                        double /*factor_lj*/, double &fforce)
{
  double *radius = atom->radius;
  double **v = atom->v, **x = atom->x;
  const double r = std::sqrt(rsq);
  const double radsum = radius[i] + radius[j];
  const double zeta = r - radsum;
  double n[3], vrel[3];
  for (int d = 0; d < 3; d++) {
    n[d] = (x[i][d] - x[j][d]) / r;
    vrel[d] = v[i][d] - v[j][d];
  }
  const double vn = dot3(vrel, n);
  double fn = 0.0, energy = 0.0;
  if (zeta < 0.0 && history && i < atom->nlocal) {
    const double *h = history->find(i, atom->tag[j], false);
    if (h) {
      const double delta = -zeta;
      fn += h[FixFlocHistory::KN] * delta * std::sqrt(delta) - h[FixFlocHistory::DN] * vn;
      energy += 0.4 * h[FixFlocHistory::KN] * delta * delta * std::sqrt(delta);
    }
  }
  const double cij = co[itype][jtype];
  fn -= cohesion(zeta, zmin_frac * radsum, hco_frac * radsum, cij);
  energy += cohesion_energy(zeta, zmin_frac * radsum, hco_frac * radsum, cij);
  if (lub_mode != LUB_OFF && zeta > 0.0 && zeta <= hlub_frac * radsum) {
    const double gap = std::max(zeta, zmin_frac * radsum);
    fn -= squeeze_resistance(mu, radius[i] * radius[j] / radsum, gap) * vn;
  }
  fforce = fn / r;
  return energy;
}

void PairFloc::write_restart_settings(FILE *fp)
{
  const double d[7] = {mu, t_c, e_dry, friction, zmin_frac, hco_frac, hlub_frac};
  const int k[2] = {lub_mode, lub_tangential};
  fwrite(d, sizeof(double), 7, fp);
  fwrite(k, sizeof(int), 2, fp);
}

void PairFloc::read_restart_settings(FILE *fp)
{
  double d[7];
  int k[2];
  if (comm->me == 0) {
    utils::sfread(FLERR, d, sizeof(double), 7, fp, nullptr, error);
    utils::sfread(FLERR, k, sizeof(int), 2, fp, nullptr, error);
  }
  MPI_Bcast(d, 7, MPI_DOUBLE, 0, world);
  MPI_Bcast(k, 2, MPI_INT, 0, world);
  mu = d[0];
  t_c = d[1];
  e_dry = d[2];
  friction = d[3];
  zmin_frac = d[4];
  hco_frac = d[5];
  hlub_frac = d[6];
  lub_mode = k[0];
  lub_tangential = k[1];
  rayfit = ray_fit(e_dry);
  tangential_coefficients(1.0, t_c, e_dry, kt_per_mass, dt_per_mass);
}

void PairFloc::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) fwrite(&co[i][j], sizeof(double), 1, fp);
    }
}

void PairFloc::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        if (me == 0) utils::sfread(FLERR, &co[i][j], sizeof(double), 1, fp, nullptr, error);
        MPI_Bcast(&co[i][j], 1, MPI_DOUBLE, 0, world);
      }
    }
}

double PairFloc::memory_usage()
{
  return Pair::memory_usage() + 2.0 * nmax_comm * sizeof(double) +
      lubpairs.capacity() * sizeof(LubPair);
}
