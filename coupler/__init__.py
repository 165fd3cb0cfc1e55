"""Cohesive particles flocculating in forced homogeneous isotropic turbulence.

Sub-packages, in the order data flows through them:

* :mod:`coupler.fluid`     -- pseudo-spectral forced turbulence (pyfftw, mpi4py)
* :mod:`coupler.coupling`  -- sampling the fluid at particles, the multiscale step loop
* :mod:`coupler.particles` -- building and driving LAMMPS (pair style ``floc`` plugin)
* :mod:`coupler.analysis`  -- floc statistics of LAMMPS dump trajectories
* :mod:`coupler.models`    -- the paper's semi-empirical flocculation models

All quantities are dimensionless as in Zhao et al.: box edge ``L0 = 1``, velocity
``U0 = 1``, fluid density ``rho_f = 1``, viscosity ``mu = nu = 1/Re``.
"""

__version__ = "0.1.0"
