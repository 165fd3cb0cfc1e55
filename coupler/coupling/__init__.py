"""Coupling the fluid grid to the particles.

* :mod:`coupler.coupling.sphere_cell_overlap` -- exact volume of a sphere inside the cells of
  a Cartesian grid (the ``phi_ik`` of the paper's eq. particle motion).
* :mod:`coupler.coupling.stencils` -- per-particle sampling stencils in node units: volume
  average over the sphere, trilinear interpolation, nearest node, and the default rule.
* :mod:`coupler.coupling.sampling` -- sampling a slab-decomposed velocity field at particle
  positions (ghost planes, routing of stray particles, one stencil for all components).
* :mod:`coupler.coupling.gather_kernels` -- the compiled gather of the sampling hot path.
* :mod:`coupler.coupling.frozen_flows` -- analytic velocity fields for scenes that need no
  fluid solver (uniform flow, frozen Taylor--Green vortex, 2-D cellular flow, shear wave).

The coupled run's step loop, built on these, lives in the other modules of this package.
"""
