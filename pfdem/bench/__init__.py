"""Benchmarks (measurements, not tests): run them with ``./run python -m pfdem.bench.NAME``."""
