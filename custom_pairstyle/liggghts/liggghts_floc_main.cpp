/* lmp_liggghts_floc: the `liggghts` executable with pair floc registered.
 *
 *   mpirun.openmpi -np P lmp_liggghts_floc -in in.deck [LIGGGHTS' other options]
 *
 * LIGGGHTS 3.8 has no plugin loader, so its own executable cannot learn pair floc; this is
 * LIGGGHTS' main() (start MPI, create the instance, read the input) with
 * floc_liggghts_register() between creating the instance and reading the input. It runs
 * on LIGGGHTS' MPI (OpenMPI on Debian), on any number of ranks. */
#include <mpi.h>

#include "input.h"
#include "lammps.h"

extern "C" int floc_liggghts_register(void *);

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);
  LAMMPS_NS::LAMMPS *lmp = new LAMMPS_NS::LAMMPS(argc, argv, MPI_COMM_WORLD);
  floc_liggghts_register(lmp);
  lmp->input->file();
  delete lmp;
  MPI_Finalize();
  return 0;
}
