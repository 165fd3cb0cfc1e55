#include "pair_floc.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_floc_history.h"
#include "fix_floc_resistance.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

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
static const char *RESISTANCE_ID = "FLOC_RESISTANCE";
static constexpr int RESTART_FORMAT = 2;    // layout of the settings and per-atom history

PairFloc::PairFloc(LAMMPS *lmp) :
    Pair(lmp), mu(-1.0), t_c(-1.0), e_dry(0.97), friction(0.15), zmin_frac(0.0015),
    hco_frac(0.05), hlub_frac(0.1), overlap_frac(0.01), fref(-1.0), tolerance(1e-3),
    lub_mode(LUB_STABLE), lub_tangential(1), drag(0), reneighbor_every(0), setup_keep(false),
    rayfit{0.0, 0.0}, co(nullptr),
    maxrad(nullptr), history(nullptr), resistance(nullptr), stats{0.0, 0.0, 0.0, 0.0, 0.0},
    solver{0.0, 0.0, 0.0, 0.0}
{
  single_enable = 1;
  restartinfo = 1;
  writedata = 1;
  no_virial_fdotr_compute = 1;    // forces go to owned atoms only: tally the virial per pair
  stats.shortest_steps = INFINITY;
}

PairFloc::~PairFloc()
{
  if (FLOC_PAIR_COPYMODE) return;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(co);
    memory->destroy(maxrad);
  }
  if (FlocEngine::fix_by_id(modify, RESISTANCE_ID)) modify->delete_fix(RESISTANCE_ID);
  if (FlocEngine::fix_by_id(modify, HISTORY_ID)) modify->delete_fix(HISTORY_ID);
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
                    [lubrication stable|explicit|off] [lubtangential yes|no]
                    [overlap f|off] [fref F] [drag yes|no] [tolerance t] */
void PairFloc::settings(int narg, char **arg)
{
  mu = t_c = -1.0;
  for (int iarg = 0; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    if (iarg + 1 >= narg) FLOC_ERROR("Pair style floc: keyword '{}' needs a value", key);
    const char *val = arg[iarg + 1];
    auto number = [&]() { return FlocEngine::numeric(lmp, FLERR, val); };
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
      else FLOC_ERROR("Pair style floc: lubrication must be stable, explicit or off, not '{}'", m);
    } else if (key == "lubtangential") {
      lub_tangential = FlocEngine::logical(lmp, FLERR, val);
    } else if (key == "overlap") {
      overlap_frac = (std::string(val) == "off") ? 0.0 : number();
      if (overlap_frac < 0.0 || overlap_frac >= 0.5)
        FLOC_ERROR("Pair style floc: overlap must be off or in (0, 0.5), got {}", val);
    } else if (key == "fref") {
      fref = number();
      if (fref < 0.0) FLOC_ERROR("Pair style floc: fref (reference load) must be >= 0, got {}", fref);
    } else if (key == "drag") {
      drag = FlocEngine::logical(lmp, FLERR, val);
    } else if (key == "tolerance") {
      tolerance = number();
      if (tolerance <= 0.0 || tolerance >= 1.0)
        FLOC_ERROR("Pair style floc: tolerance must be in (0, 1), got {}", tolerance);
    } else
      FLOC_ERROR("Pair style floc: unknown keyword '{}' (known: mu tc edry friction zmin "
                 "hco hlub lubrication lubtangential overlap fref drag tolerance)", key);
  }
  if (mu < 0.0) FLOC_ERROR("Pair style floc: keyword 'mu' (fluid viscosity, >= 0) is required");
  if (t_c <= 0.0) FLOC_ERROR("Pair style floc: keyword 'tc' (contact duration, > 0) is required");
  if (e_dry <= 0.0 || e_dry > 1.0) FLOC_ERROR("Pair style floc: edry must be in (0, 1], got {}", e_dry);
  if (friction < 0.0) FLOC_ERROR("Pair style floc: friction must be >= 0, got {}", friction);
  if (hco_frac <= 0.0) FLOC_ERROR("Pair style floc: hco must be > 0, got {}", hco_frac);
  if (zmin_frac <= 0.0 || zmin_frac >= hco_frac)
    FLOC_ERROR("Pair style floc: zmin must satisfy 0 < zmin < hco, got zmin {} hco {}", zmin_frac, hco_frac);
  // the logarithmic shear resistance ln((a1+a2)/(2 gap)) must stay positive inside the range
  if (hlub_frac <= zmin_frac || hlub_frac >= 0.5)
    FLOC_ERROR("Pair style floc: hlub must satisfy zmin < hlub < 0.5, got {}", hlub_frac);
  rayfit = ray_fit(e_dry);
  // created now (when the box exists) so that thermo_style and variables can name it before
  // the first run; init moves it behind any fix defined later (place_resistance_fix). A
  // pair_style given before the box (as read_data of Pair Coeffs needs) gets it at init.
  if (domain->box_exist && !FlocEngine::fix_by_id(modify, RESISTANCE_ID))
    FlocEngine::add_fix(modify, std::string(RESISTANCE_ID) + " all floc/resistance");
}

// pair_coeff I J Co
void PairFloc::coeff(int narg, char **arg)
{
  if (narg != 3) FLOC_ERROR("Pair coeff for floc takes exactly one value: pair_coeff I J Co");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  FlocEngine::bounds(lmp, FLERR, arg[0], atom->ntypes, ilo, ihi);
  FlocEngine::bounds(lmp, FLERR, arg[1], atom->ntypes, jlo, jhi);
  const double co_one = FlocEngine::numeric(lmp, FLERR, arg[2]);
  if (co_one < 0.0) FLOC_ERROR("Pair coeff for floc: cohesive number Co must be >= 0, got {}", co_one);
  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = std::max(jlo, i); j <= jhi; j++) {
      co[i][j] = co_one;
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0) FLOC_ERROR("Incorrect args for pair coefficients");
}

/* pair_modify reneighbor N: fix floc/resistance asks for a neighbor-list rebuild at every
   step that is a multiple of N (0: only LAMMPS' own rebuilds); pair_modify setup keep|solve:
   keep leaves the forces, torques and the implicit solver's state of the last step untouched
   by a run's setup (the caller restores the forces: exact restarts). Other keywords are
   LAMMPS' own. */
void PairFloc::modify_params(int narg, char **arg)
{
  std::vector<char *> rest;
  for (int i = 0; i < narg; i++) {
    const std::string key = arg[i];
    if (key == "reneighbor") {
      if (i + 1 >= narg) FLOC_ERROR("pair_modify reneighbor: expected a step interval N >= 0");
      reneighbor_every = FlocEngine::bnumeric(lmp, FLERR, arg[++i]);
      if (reneighbor_every < 0) FLOC_ERROR("pair_modify reneighbor: N must be >= 0");
    } else if (key == "setup") {
      if (i + 1 >= narg) FLOC_ERROR("pair_modify setup: expected keep or solve");
      const std::string val = arg[++i];
      if (val != "keep" && val != "solve")
        FLOC_ERROR("pair_modify setup {}: expected keep or solve", val);
      setup_keep = (val == "keep");
    } else {
      rest.push_back(arg[i]);
    }
  }
  if (!rest.empty()) Pair::modify_params(static_cast<int>(rest.size()), rest.data());
}

void PairFloc::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    FLOC_ERROR("Pair style floc requires atom_style sphere (per-atom radius, mass, omega, torque)");
  if (comm->ghost_velocity == 0)
    FLOC_ERROR("Pair style floc requires ghost atoms to store velocities: use 'comm_modify vel yes'");
  if (mu < 0.0) FLOC_ERROR("Pair style floc: pair_style settings are missing");
  if (FlocEngine::is_respa(update->integrate_style))
    FLOC_ERROR("Pair style floc does not support run_style respa");

  // half list with newton off: pairs across ranks are evaluated on both (see pair_floc.h)
  FlocEngine::request_half_newton_off(neighbor, this);

  history = dynamic_cast<FixFlocHistory *>(FlocEngine::fix_by_id(modify, HISTORY_ID));
  if (!history)
    history = dynamic_cast<FixFlocHistory *>(FlocEngine::add_fix(modify, std::string(HISTORY_ID) + " all floc/history"));
  if (!history) FLOC_ERROR("Pair style floc: could not create its fix floc/history");
  place_resistance_fix();

  // largest radius per type: the interaction range beyond contact is a fraction of the mean
  // diameter, so the type cutoff is (Rmax_i + Rmax_j)(1 + max(hco, hlub))
  const int ntypes = atom->ntypes;
  std::vector<double> local(ntypes + 1, 0.0);
  for (int i = 0; i < atom->nlocal; i++)
    local[atom->type[i]] = std::max(local[atom->type[i]], atom->radius[i]);
  MPI_Allreduce(local.data(), maxrad, ntypes + 1, MPI_DOUBLE, MPI_MAX, world);

  if (update->dt > 0.0 && t_c < MIN_CONTACT_STEPS * update->dt && comm->me == 0)
    FLOC_WARNING("Pair style floc: contact duration tc = {} is resolved by only {:.1f} "
                   "time steps (fewer than {}): collisions will be inaccurate", t_c,
                   t_c / update->dt, MIN_CONTACT_STEPS);
  if (overlap_frac > 0.0 && fref < 0.0 && comm->me == 0)
    for (int i = 1; i <= ntypes; i++)
      for (int j = i; j <= ntypes; j++)
        if (setflag[i][j] && co[i][j] == 0.0)
          FLOC_WARNING("Pair style floc: no reference load for types {} {} (Co = 0, "
                         "no fref): their static overlap is not bounded", i, j);
}

/* fix floc/resistance applies the implicit lubrication and drag from the total force of the
   step, so it must be the last fix acting in post_force: created here, and moved to the end
   (deleted and created again; it keeps no state of its own) whenever a user fix with
   post_force was defined after it. */
void PairFloc::place_resistance_fix()
{
  int mine = modify->find_fix(RESISTANCE_ID);
  int last = -1;
  for (int i = 0; i < modify->nfix; i++)
    if (modify->fmask[i] & FixConst::POST_FORCE) last = i;
  if (mine >= 0 && mine != last) {
    modify->delete_fix(RESISTANCE_ID);
    mine = -1;
  }
  if (mine < 0) FlocEngine::add_fix(modify, std::string(RESISTANCE_ID) + " all floc/resistance");
  resistance = dynamic_cast<FixFlocResistance *>(FlocEngine::fix_by_id(modify, RESISTANCE_ID));
  if (!resistance) FLOC_ERROR("Pair style floc: could not create its fix floc/resistance");
}

// write_data: the "Pair Coeffs" section (I Co for like types) and, with `write_data ... pair
// ij`, the "PairIJ Coeffs" section (I J Co). There is no mixing rule: a data file with
// several types needs the ij form to be read back (or pair_coeff commands after it).
void PairFloc::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++) fprintf(fp, "%d %.17g\n", i, co[i][i]);
}

void PairFloc::write_data_all(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) fprintf(fp, "%d %d %.17g\n", i, j, co[i][j]);
}

double PairFloc::init_one(int i, int j)
{
  if (setflag[i][j] == 0)
    FLOC_ERROR("Pair style floc: pair_coeff {} {} (cohesive number Co) is not set", i, j);
  co[j][i] = co[i][j];
  return (maxrad[i] + maxrad[j]) * (1.0 + std::max(hco_frac, hlub_frac));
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

/* Contact (zeta < 0), Biegert et al. (2017): normal Hertz spring + dashpot and tangential
   spring + dashpot, all set at the first overlap (calibrate_contact in floc_forces.h); the
   tangential spring acts on the accumulated tangential displacement, capped by Coulomb
   friction. Returns the normal force fn on a along n (> 0 repulsive) and the tangential force
   ft on a. */
void PairFloc::contact(int a, int b, int nlocal, const double *n, double r, double zeta,
                       double &fn, double *ft, double &energy)
{
  double *radius = atom->radius, *rmass = atom->rmass;
  tagint *tag = atom->tag;
  const double radsum = radius[a] + radius[b];
  const double la = radius[a] * r / radsum, lb = radius[b] * r / radsum;
  const double meff = rmass[a] * rmass[b] / (rmass[a] + rmass[b]);
  const double delta = -zeta;
  stats.largest_overlap = std::max(stats.largest_overlap, delta / radsum);

  double gt[3];
  const double vn = surface_velocity(a, b, n, la, lb, gt);

  double *ha = (a < nlocal) ? history->find(a, tag[b]) : nullptr;
  double *hb = (b < nlocal) ? history->find(b, tag[a]) : nullptr;
  if (!ha && !hb) {
    // first overlap. Calibration speed of Biegert et al.: the impact speed, floored for slow
    // contacts (their eq. 23) and, for pairs created overlapping at rest, at pi delta / T_c
    // (which resolves the present overlap within one contact time)
    const double rho = (rmass[a] + rmass[b]) /
        (4.0 / 3.0 * PI * (std::pow(radius[a], 3) + std::pow(radius[b], 3)));
    const double u_in = std::max(-vn, 0.0);
    const double u_overlap = PI * delta / t_c;
    const double u_cal = std::max(std::max(u_in, impact_velocity_floor(mu, rho, radsum)),
                                  std::max(u_overlap, 1e-6 * radsum / t_c));
    const double t_min = MIN_CONTACT_STEPS * update->dt;
    const double delta_ref = overlap_frac * radsum;
    const double load = (fref >= 0.0) ? fref : co[atom->type[a]][atom->type[b]];
    const double k_static = delta_ref > 0.0 ? stiffness_for_static_overlap(load, delta_ref) : 0.0;
    // resolution: the impact, or the release of an overlap present at creation within t_min
    const double u_res = std::max(u_in, PI * delta / t_min);
    const ContactCoefficients cc = calibrate_contact(rayfit, e_dry, meff, u_in, u_cal, t_c,
                                                     k_static, delta_ref, u_res, t_min);
    if (a < nlocal) {
      stats.collisions += 1.0;
      if (cc.capped) stats.capped += 1.0;
      stats.fastest_impact = std::max(stats.fastest_impact, u_in);
      if (u_res > 0.0)
        stats.shortest_steps = std::min(stats.shortest_steps,
                                        hertz_duration(rayfit, meff, u_res, cc.k_n) / update->dt);
    }
    // both copies are added before either is written: growing the table for the second
    // would move the first
    history->reserve(1 + std::max(a < nlocal ? history->partners(a) : 0,
                                  b < nlocal ? history->partners(b) : 0));
    if (a < nlocal) ha = history->add(a, tag[b]);
    if (b < nlocal) hb = history->add(b, tag[a]);
    for (double *h : {ha, hb})
      if (h) {
        h[FixFlocHistory::KN] = cc.k_n;
        h[FixFlocHistory::DN] = cc.d_n;
        h[FixFlocHistory::KT] = cc.k_t;
        h[FixFlocHistory::DT] = cc.d_t;
      }
  }
  const double *h = ha ? ha : hb;
  const double kn = h[FixFlocHistory::KN], dn = h[FixFlocHistory::DN];
  const double kt = h[FixFlocHistory::KT], dt_damp = h[FixFlocHistory::DT];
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
  // the force evaluation of a run's setup repeats the last step's: accumulate nothing then,
  // and leave the stored spring as it is (below)
  const bool setup = update->setupflag;
  const double dt = setup ? 0.0 : update->dt;
  for (int d = 0; d < 3; d++) zt[d] += gt[d] * dt;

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
    if (setup) break;
    if (ha) ha[FixFlocHistory::ZT + d] = zt[d];
    if (hb) hb[FixFlocHistory::ZT + d] = -zt[d];
  }
  energy += 0.4 * kn * delta * delta * std::sqrt(delta) + 0.5 * kt * dot3(zt, zt);
}

void PairFloc::compute(int eflag, int vflag)
{
  FLOC_PAIR_EV_INIT(eflag, vflag);

  double **x = atom->x;
  double *radius = atom->radius;
  int *type = atom->type;
  tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const double range_frac = std::max(hco_frac, hlub_frac);
  const bool implicit = implicit_lubrication();
  lubbonds.clear();
  stats.largest_overlap = 0.0;

  const int inum = list->inum;
  int *ilist = list->ilist, *numneigh = list->numneigh, **firstneigh = list->firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double del[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
      const double rsq = dot3(del, del);
      const double radsum = radius[i] + radius[j];    // = mean diameter (D_a + D_b)/2
      const double rcut = radsum * (1.0 + range_frac);
      if (rsq >= rcut * rcut) continue;
      // evaluate in tag order so that both ranks holding this pair compute identical numbers
      // (the range test above is symmetric: it needs no order)
      int a = i, b = j;
      if (tag[j] < tag[i]) {
        std::swap(a, b);
        for (int d = 0; d < 3; d++) del[d] = -del[d];
      }
      const double r = std::sqrt(rsq);
      const double zeta = r - radsum;
      const double n[3] = {del[0] / r, del[1] / r, del[2] / r};
      const double la = radius[a] * r / radsum, lb = radius[b] * r / radsum;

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
        const double gamma_n = squeeze_resistance(mu, radius[a] * radius[b] / radsum, gap);
        const double gamma_t = lub_tangential ? shear_resistance(mu, radius[a], radius[b], gap) : 0.0;
        if (implicit) {
          lubbonds.push_back({a, b, {n[0], n[1], n[2]}, r, la, lb, gamma_n, gamma_t});
        } else {
          double gt[3];
          const double vn = surface_velocity(a, b, n, la, lb, gt);
          fn -= gamma_n * vn;
          for (int d = 0; d < 3; d++) ft[d] -= gamma_t * gt[d];
        }
      }

      if (fn == 0.0 && ft[0] == 0.0 && ft[1] == 0.0 && ft[2] == 0.0 && energy == 0.0) continue;
      double fa[3];
      for (int d = 0; d < 3; d++) fa[d] = fn * n[d] + ft[d];
      apply_pair_force(a, b, nlocal, fa, n, la, lb, ft);
      if (evflag) ev_tally_xyz(a, b, nlocal, 0, energy, 0.0, fa[0], fa[1], fa[2], del[0], del[1], del[2]);
    }
  }

  // contacts of owned atoms that were not visited in contact this time have ended
  history->prune_unmarked(nlocal);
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
  const int k[4] = {RESTART_FORMAT, lub_mode, lub_tangential, drag};
  const double d[10] = {mu, t_c, e_dry, friction, zmin_frac, hco_frac, hlub_frac, overlap_frac,
                        fref, tolerance};
  fwrite(k, sizeof(int), 4, fp);
  fwrite(d, sizeof(double), 10, fp);
}

void PairFloc::read_restart_settings(FILE *fp FLOC_RESTART_VERSION)
{
  int k[4];
  double d[10];
  if (comm->me == 0) FlocEngine::sfread(lmp, FLERR, k, sizeof(int), 1, fp);
  MPI_Bcast(k, 1, MPI_INT, 0, world);
  if (k[0] != RESTART_FORMAT)
    FLOC_ERROR("Pair style floc: the restart file was written by another version of "
               "the plugin (settings format {}, this one reads {}); rerun from a data file", k[0],
               RESTART_FORMAT);
  if (comm->me == 0) {
    FlocEngine::sfread(lmp, FLERR, k + 1, sizeof(int), 3, fp);
    FlocEngine::sfread(lmp, FLERR, d, sizeof(double), 10, fp);
  }
  MPI_Bcast(k, 4, MPI_INT, 0, world);
  MPI_Bcast(d, 10, MPI_DOUBLE, 0, world);
  lub_mode = k[1];
  lub_tangential = k[2];
  drag = k[3];
  mu = d[0];
  t_c = d[1];
  e_dry = d[2];
  friction = d[3];
  zmin_frac = d[4];
  hco_frac = d[5];
  hlub_frac = d[6];
  overlap_frac = d[7];
  fref = d[8];
  tolerance = d[9];
  rayfit = ray_fit(e_dry);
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

void PairFloc::read_restart(FILE *fp FLOC_RESTART_VERSION)
{
  read_restart_settings(fp FLOC_RESTART_VERSION_ARGS);
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) FlocEngine::sfread(lmp, FLERR, &setflag[i][j], sizeof(int), 1, fp);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        if (me == 0) FlocEngine::sfread(lmp, FLERR, &co[i][j], sizeof(double), 1, fp);
        MPI_Bcast(&co[i][j], 1, MPI_DOUBLE, 0, world);
      }
    }
}

double PairFloc::memory_usage()
{
  return Pair::memory_usage() + lubbonds.capacity() * sizeof(LubBond);
}
