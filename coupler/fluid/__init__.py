"""Pseudo-spectral forced homogeneous isotropic turbulence (paper section 3).

Modules: :mod:`~coupler.fluid.fft` (slab FFT plans), :mod:`~coupler.fluid.wavenumbers`
(wavenumbers, dealiasing, Parseval weights), :mod:`~coupler.fluid.forcing`
(Eswaran-Pope OU forcing), :mod:`~coupler.fluid.solver` (the time stepper),
:mod:`~coupler.fluid.diagnostics` (statistics, spectra), :mod:`~coupler.fluid.io`
(checkpoints, statistics files, XDMF snapshots), :mod:`~coupler.fluid.plots` (PNGs).

API for a driver (e.g. the coupled run), the same with any number of MPI ranks::

    from mpi4py import MPI
    from coupler.config import load_case
    from coupler.fluid import TurbulenceSolver, statistics

    case = load_case("cases/Tur5.toml", n_ranks=MPI.COMM_WORLD.size, require=("fluid",))
    fluid = TurbulenceSolver.from_case(case, comm=MPI.COMM_WORLD)
    i0, i1 = fluid.x_slab          # global x-node indices [i0, i1) held by this rank
    while fluid.time < 10.0:
        dt = fluid.step()          # one adaptive RK3 step (CFL <= 0.5); returns dt
        u = fluid.velocity()       # (3, i1 - i0, N, N) at fluid.time, read-only view
    stats = statistics(fluid)      # k, epsilon, eta, u_rms, Re_lambda, G, ...
    fluid.save_checkpoint("fluid.h5"); fluid.load_checkpoint("fluid.h5")
    fluid.load_checkpoint("coarse.h5", regrid=True)   # a state of another grid

Every call is collective over the communicator. ``step()`` raises :class:`FluidBlowUp`
(naming the CFL number) when the state becomes non-finite or explodes. More in
docs/fluid.md.

``fluid.step(max_dt=...)`` shortens a step to land on an output time; ``fluid.dt`` and
``fluid.cfl`` describe the last step; calling ``velocity()`` before ``step()`` costs no
extra transform (the step reuses it). Node (i, j, k) sits at (i, j, k) / N.
"""
from .diagnostics import STAT_KEYS, derived, spectra, statistics
from .forcing import EswaranPopeForcing, eswaran_pope_epsilon, forced_modes
from .io import CheckpointError, load_checkpoint, save_checkpoint, write_snapshot
from .solver import FluidBlowUp, TurbulenceSolver


__all__ = ["TurbulenceSolver", "FluidBlowUp", "statistics", "spectra", "derived",
           "STAT_KEYS", "EswaranPopeForcing", "eswaran_pope_epsilon", "forced_modes",
           "save_checkpoint", "load_checkpoint", "CheckpointError", "write_snapshot"]
