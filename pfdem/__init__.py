"""pfdem: finite-discrete element simulation of blasting-induced fracture in
polycrystalline rock, MPI-parallel on PETSc DMPlex.

The pipeline a scene travels, one subpackage per stage:
``scene`` -> ``microstructure`` -> ``mesh`` -> ``partition`` -> (solver) -> ``output``.
"""

__version__ = "0.1.0"
