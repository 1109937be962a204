"""pfdem: finite-discrete element simulation of blasting-induced fracture in
polycrystalline rock, MPI-parallel on PETSc DMPlex.

The pipeline a scene travels, one subpackage per stage:
``scene`` -> ``microstructure`` -> ``mesh`` -> ``partition`` -> (solver) -> ``output``.
"""

__version__ = "0.1.0"

from pfdem.kernel_cache import drop_stale_cache  # noqa: E402

drop_stale_cache()  # before any compiled kernel is loaded from numba's cache
