"""LAMMPS side: creating instances with the ``floc`` plugin, building particle systems."""
