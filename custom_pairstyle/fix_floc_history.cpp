#include "fix_floc_history.h"

#include "atom.h"
#include "error.h"
#include "memory.h"

#include <cstring>

using namespace LAMMPS_NS;

FixFlocHistory::FixFlocHistory(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), npartner(nullptr), partner(nullptr), marked(nullptr), values(nullptr)
{
  if (narg != 3) error->all(FLERR, "Illegal fix floc/history command: it takes no arguments");
  restart_peratom = 1;
  create_attribute = 1;
  FixFlocHistory::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) npartner[i] = 0;
}

FixFlocHistory::~FixFlocHistory()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(npartner);
  memory->destroy(partner);
  memory->destroy(marked);
  memory->destroy(values);
}

int FixFlocHistory::setmask()
{
  return 0;    // no time-integration hooks: the pair style reads and writes the data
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
  int k = npartner[i];
  if (k == MAXPARTNER)
    error->one(FLERR, "fix floc/history: atom {} has more than {} simultaneous contacts",
               atom->tag[i], MAXPARTNER);
  partner[i][k] = jtag;
  marked[i][k] = 1;
  double *v = &values[i][k * NVALUE];
  for (int m = 0; m < NVALUE; m++) v[m] = 0.0;
  npartner[i] = k + 1;
  return v;
}

void FixFlocHistory::remove_slot(int i, int k)
{
  int last = --npartner[i];    // move the last contact into the freed slot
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
  memory->grow(partner, nmax, MAXPARTNER, "floc/history:partner");
  memory->grow(marked, nmax, MAXPARTNER, "floc/history:marked");
  memory->grow(values, nmax, MAXPARTNER * NVALUE, "floc/history:values");
}

void FixFlocHistory::copy_arrays(int i, int j, int /*delflag*/)
{
  npartner[j] = npartner[i];
  memcpy(partner[j], partner[i], npartner[i] * sizeof(tagint));
  memcpy(marked[j], marked[i], npartner[i]);
  memcpy(values[j], values[i], npartner[i] * NVALUE * sizeof(double));
}

void FixFlocHistory::set_arrays(int i)
{
  npartner[i] = 0;
}

// Exchange and restart buffers: npartner, then per partner its tag and NVALUE values.
int FixFlocHistory::pack_exchange(int i, double *buf)
{
  int m = 0;
  buf[m++] = npartner[i];
  for (int k = 0; k < npartner[i]; k++) {
    buf[m++] = ubuf(partner[i][k]).d;
    for (int v = 0; v < NVALUE; v++) buf[m++] = values[i][k * NVALUE + v];
  }
  return m;
}

int FixFlocHistory::unpack_exchange(int nlocal, double *buf)
{
  int m = 0;
  npartner[nlocal] = static_cast<int>(buf[m++]);
  for (int k = 0; k < npartner[nlocal]; k++) {
    partner[nlocal][k] = (tagint) ubuf(buf[m++]).i;
    marked[nlocal][k] = 0;
    for (int v = 0; v < NVALUE; v++) values[nlocal][k * NVALUE + v] = buf[m++];
  }
  return m;
}

int FixFlocHistory::pack_restart(int i, double *buf)
{
  int n = pack_exchange(i, buf + 1);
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
  return 2 + npartner[nlocal] * (1 + NVALUE);
}

int FixFlocHistory::maxsize_restart()
{
  return 2 + MAXPARTNER * (1 + NVALUE);
}

double FixFlocHistory::memory_usage()
{
  double n = atom->nmax;
  return n * (sizeof(int) + MAXPARTNER * (sizeof(tagint) + 1 + NVALUE * sizeof(double)));
}
