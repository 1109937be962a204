"""Constitutive laws as small pure numpy functions: no PETSc, no MPI, SI units."""
