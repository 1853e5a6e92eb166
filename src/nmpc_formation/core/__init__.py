"""Pure core (numpy + numba, no rclpy): dynamics, NMPCF solver, estimators, scenarios, simulator, metrics."""

from .jit_cache import configure as _configure_jit_cache

_configure_jit_cache()  # before any core module compiles: numba's cache keyed by the core's compiled sources
