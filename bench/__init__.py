"""Benchmarks of the NMPCF solver (not part of the installed package)."""
