/* fix floc/history: the per-atom state of pair style floc.
 *
 * Contacts: every atom keeps a list of the partners it is in contact with (by atom tag) and,
 * per partner, NVALUE doubles: the normal stiffness k_n and dashpot d_n and the tangential
 * spring k_t and dashpot d_t calibrated at impact, and the accumulated tangential spring
 * displacement zeta_t (3 components, in the frame of the atom that owns the copy). Both atoms
 * of a contact hold a copy (the partner's with zeta_t negated); the pair style keeps them
 * identical. The list grows as needed: no number of simultaneous contacts stops a run.
 *
 * Resistance: per atom, the lubrication force and torque of the last step (NRESIST doubles),
 * the starting guess of the next implicit solve of fix floc/resistance.
 *
 * Because the data live with the atoms, they follow atoms through sorting, migration between
 * MPI ranks and restart files, and survive any rebuild of the neighbor list.
 *
 * The pair style creates this fix itself (ID FLOC_HISTORY); users never write it. */
#ifndef LMP_FIX_FLOC_HISTORY_H
#define LMP_FIX_FLOC_HISTORY_H

#include "fix.h"
#include "floc_engine.h"

namespace LAMMPS_NS {

class FixFlocHistory : public Fix {
 public:
  static constexpr int NVALUE = 7;     // k_n, d_n, k_t, d_t, zeta_t[3]
  enum { KN = 0, DN = 1, KT = 2, DT = 3, ZT = 4 };
  static constexpr int NRESIST = 6;    // lubrication force[3] and torque[3] of the last step

  FixFlocHistory(class LAMMPS *, int, char **);
  ~FixFlocHistory() override;
  int setmask() override;

  // history of local atom i with partner tag jtag: pointer to its NVALUE doubles, or nullptr;
  // mark = true flags the contact as still active in this force evaluation
  double *find(int i, tagint jtag, bool mark = true);
  // new zeroed (and marked) slot for local atom i and partner jtag; grows the storage, which
  // moves every atom's slots: pointers from find() or add() are then invalid (see reserve)
  double *add(int i, tagint jtag);
  // room for `need` partners per atom, so that the next add() calls up to it move nothing
  void reserve(int need) { ensure_capacity(need); }
  // forget every contact of the first nlocal atoms not marked since the last call, and clear
  // the marks: contacts that ended (or left the neighbor list) disappear in one sweep
  void prune_unmarked(int nlocal);
  int partners(int i) const { return npartner[i]; }
  // the NRESIST doubles of local atom i
  double *resistance(int i) { return resist[i]; }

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
  int nmax_atoms;      // rows allocated (atom->nmax)
  int capacity;        // partner slots per atom on this rank
  int *npartner;
  tagint **partner;
  unsigned char **marked;    // transient, within one force evaluation: not communicated
  double **values;           // values[i][k*NVALUE + v]
  double **resist;

  void remove_slot(int i, int k);
  void ensure_capacity(int need);
};

}    // namespace LAMMPS_NS

#endif
