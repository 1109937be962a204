"""Explicit FDEM dynamics: the per-rank model, the ghost exchange, the central-difference stepper."""
