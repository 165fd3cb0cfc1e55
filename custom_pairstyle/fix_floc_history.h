/* fix floc/history: the per-atom contact history of pair style floc.
 *
 * Every atom keeps a short list of the partners it is in contact with (by atom tag) and, per
 * partner, NVALUE doubles: the normal stiffness k_n and damping d_n calibrated at impact and
 * the accumulated tangential spring displacement zeta_t (3 components, in the frame of the
 * atom that owns the copy). Both atoms of a contact hold a copy (the partner's with zeta_t
 * negated); the pair style keeps them identical. Because the data live with the atoms, they
 * follow atoms through sorting, migration between MPI ranks and restart files, and survive
 * any rebuild of the neighbor list.
 *
 * The pair style creates this fix itself (ID FLOC_HISTORY); users never write it. */
#ifndef LMP_FIX_FLOC_HISTORY_H
#define LMP_FIX_FLOC_HISTORY_H

#include "fix.h"

namespace LAMMPS_NS {

class FixFlocHistory : public Fix {
 public:
  static constexpr int MAXPARTNER = 24;    // contacts per atom (12 for close-packed monodisperse)
  static constexpr int NVALUE = 5;         // k_n, d_n, zeta_t[3]
  enum { KN = 0, DN = 1, ZT = 2 };

  FixFlocHistory(class LAMMPS *, int, char **);
  ~FixFlocHistory() override;
  int setmask() override;

  // history of local atom i with partner tag jtag: pointer to its NVALUE doubles, or nullptr;
  // mark = true flags the contact as still active in this force evaluation
  double *find(int i, tagint jtag, bool mark = true);
  // new zeroed (and marked) slot for local atom i and partner jtag (error past MAXPARTNER)
  double *add(int i, tagint jtag);
  // forget every contact of the first nlocal atoms not marked since the last call, and clear
  // the marks: contacts that ended (or left the neighbor list) disappear in one sweep
  void prune_unmarked(int nlocal);
  int partners(int i) const { return npartner[i]; }

 private:
  void remove_slot(int i, int k);
 public:

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  double memory_usage() override;

 private:
  int *npartner;
  tagint **partner;
  unsigned char **marked;    // transient, within one force evaluation: not communicated
  double **values;    // values[i][k*NVALUE + v]
};

}    // namespace LAMMPS_NS

#endif
