#include "fix_floc_history.h"

#include "atom.h"
#include "error.h"
#include "memory.h"

#include <algorithm>
#include <cstring>

using namespace LAMMPS_NS;

// partner slots per atom to start with: the kissing number of equal spheres
static constexpr int INITIAL_CAPACITY = 12;

FixFlocHistory::FixFlocHistory(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), nmax_atoms(0), capacity(INITIAL_CAPACITY), npartner(nullptr),
    partner(nullptr), marked(nullptr), values(nullptr), resist(nullptr)
{
  if (narg != 3) FLOC_ERROR("Illegal fix floc/history command: it takes no arguments");
  restart_peratom = 1;
  create_attribute = 1;
  FixFlocHistory::grow_arrays(atom->nmax);
  atom->add_callback(FlocEngine::ATOM_GROW);
  atom->add_callback(FlocEngine::ATOM_RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
}

FixFlocHistory::~FixFlocHistory()
{
  atom->delete_callback(id, FlocEngine::ATOM_GROW);
  atom->delete_callback(id, FlocEngine::ATOM_RESTART);
  memory->destroy(npartner);
  memory->destroy(partner);
  memory->destroy(marked);
  memory->destroy(values);
  memory->destroy(resist);
}

int FixFlocHistory::setmask()
{
  return 0;    // no time-integration hooks: the pair style and fix floc/resistance use the data
}

double *FixFlocHistory::find(int i, tagint jtag, bool mark)
{
  for (int k = 0; k < npartner[i]; k++)
    if (partner[i][k] == jtag) {
      if (mark) marked[i][k] = 1;
      return &values[i][k * NVALUE];
    }
  return nullptr;
}

double *FixFlocHistory::add(int i, tagint jtag)
{
  const int k = npartner[i];
  ensure_capacity(k + 1);
  partner[i][k] = jtag;
  marked[i][k] = 1;
  double *v = &values[i][k * NVALUE];
  for (int m = 0; m < NVALUE; m++) v[m] = 0.0;
  npartner[i] = k + 1;
  return v;
}

/* Re-allocate the per-atom partner lists with at least `need` slots (doubling), keeping every
   atom's contacts. Ranks grow independently; exchange and restart buffers carry the count. */
void FixFlocHistory::ensure_capacity(int need)
{
  if (need <= capacity) return;
  const int cap = std::max(need, 2 * capacity);
  tagint **p = nullptr;
  unsigned char **mk = nullptr;
  double **val = nullptr;
  memory->create(p, nmax_atoms, cap, "floc/history:partner");
  memory->create(mk, nmax_atoms, cap, "floc/history:marked");
  memory->create(val, nmax_atoms, cap * NVALUE, "floc/history:values");
  for (int i = 0; i < nmax_atoms; i++) {
    const int n = npartner[i];
    memcpy(p[i], partner[i], n * sizeof(tagint));
    memcpy(mk[i], marked[i], n);
    memcpy(val[i], values[i], n * NVALUE * sizeof(double));
  }
  memory->destroy(partner);
  memory->destroy(marked);
  memory->destroy(values);
  partner = p;
  marked = mk;
  values = val;
  capacity = cap;
}

void FixFlocHistory::remove_slot(int i, int k)
{
  const int last = --npartner[i];    // move the last contact into the freed slot
  if (k != last) {
    partner[i][k] = partner[i][last];
    marked[i][k] = marked[i][last];
    memcpy(&values[i][k * NVALUE], &values[i][last * NVALUE], NVALUE * sizeof(double));
  }
}

void FixFlocHistory::prune_unmarked(int nlocal)
{
  for (int i = 0; i < nlocal; i++)
    for (int k = npartner[i] - 1; k >= 0; k--) {
      if (!marked[i][k]) remove_slot(i, k);
      else marked[i][k] = 0;
    }
}

void FixFlocHistory::grow_arrays(int nmax)
{
  memory->grow(npartner, nmax, "floc/history:npartner");
  memory->grow(partner, nmax, capacity, "floc/history:partner");
  memory->grow(marked, nmax, capacity, "floc/history:marked");
  memory->grow(values, nmax, capacity * NVALUE, "floc/history:values");
  memory->grow(resist, nmax, NRESIST, "floc/history:resist");
  for (int i = nmax_atoms; i < nmax; i++) npartner[i] = 0;    // rows never used so far
  nmax_atoms = nmax;
}

void FixFlocHistory::copy_arrays(int i, int j, int /*delflag*/)
{
  npartner[j] = npartner[i];
  memcpy(partner[j], partner[i], npartner[i] * sizeof(tagint));
  memcpy(marked[j], marked[i], npartner[i]);
  memcpy(values[j], values[i], npartner[i] * NVALUE * sizeof(double));
  memcpy(resist[j], resist[i], NRESIST * sizeof(double));
}

void FixFlocHistory::set_arrays(int i)
{
  npartner[i] = 0;
  for (int m = 0; m < NRESIST; m++) resist[i][m] = 0.0;
}

// Exchange and restart buffers: the NRESIST resistance values, npartner, then per partner
// its tag and NVALUE values.
int FixFlocHistory::pack_exchange(int i, double *buf)
{
  int m = 0;
  for (int v = 0; v < NRESIST; v++) buf[m++] = resist[i][v];
  buf[m++] = npartner[i];
  for (int k = 0; k < npartner[i]; k++) {
    buf[m++] = FlocEngine::tag_as_double(partner[i][k]);
    for (int v = 0; v < NVALUE; v++) buf[m++] = values[i][k * NVALUE + v];
  }
  return m;
}

int FixFlocHistory::unpack_exchange(int nlocal, double *buf)
{
  int m = 0;
  for (int v = 0; v < NRESIST; v++) resist[nlocal][v] = buf[m++];
  const int n = static_cast<int>(buf[m++]);
  ensure_capacity(n);
  npartner[nlocal] = n;
  for (int k = 0; k < n; k++) {
    partner[nlocal][k] = FlocEngine::double_as_tag(buf[m++]);
    marked[nlocal][k] = 0;
    for (int v = 0; v < NVALUE; v++) values[nlocal][k * NVALUE + v] = buf[m++];
  }
  return m;
}

int FixFlocHistory::pack_restart(int i, double *buf)
{
  const int n = pack_exchange(i, buf + 1);
  buf[0] = n + 1;    // LAMMPS convention: first value is the count including itself
  return n + 1;
}

void FixFlocHistory::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  unpack_exchange(nlocal, &extra[nlocal][m + 1]);
}

int FixFlocHistory::size_restart(int nlocal)
{
  return 2 + NRESIST + npartner[nlocal] * (1 + NVALUE);
}

// Largest record of any atom on any rank (LAMMPS sizes the restart buffers of every rank
// from it; called on all ranks by write_restart).
int FixFlocHistory::maxsize_restart()
{
  int most = 0, most_all = 0;
  for (int i = 0; i < atom->nlocal; i++) most = std::max(most, npartner[i]);
  MPI_Allreduce(&most, &most_all, 1, MPI_INT, MPI_MAX, world);
  return 2 + NRESIST + most_all * (1 + NVALUE);
}

double FixFlocHistory::memory_usage()
{
  const double n = nmax_atoms;
  return n * (sizeof(int) + NRESIST * sizeof(double) +
              capacity * (sizeof(tagint) + 1 + NVALUE * sizeof(double)));
}
