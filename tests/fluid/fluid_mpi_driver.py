"""Child process of test_fluid_mpi.py: run the forced solver on COMM_WORLD, write the
gathered velocity after 20 steps and a checkpoint after 10 (argv[1]: output dir)."""
import os
import sys

import numpy as np
from mpi4py import MPI

from coupler.fluid import TurbulenceSolver
from coupler.fluid.io import gather_physical

out = sys.argv[1]
s = TurbulenceSolver(16, 2000.0, 5.5e4, comm=MPI.COMM_WORLD, init="random", init_urms=0.05)
for i in range(20):
    s.step()
    if i == 9:
        s.save_checkpoint(os.path.join(out, "ckpt_np%d.h5" % s.comm.size))
u = gather_physical(s, s.velocity())
if s.comm.rank == 0:
    np.save(os.path.join(out, "u_np%d.npy" % s.comm.size), u)
    np.save(os.path.join(out, "t_np%d.npy" % s.comm.size), np.array([s.time]))
