"""Benchmark-only adapters of the solver's peers (acados, OpEn) on the NMPCF problem.

Nothing in ``src/`` imports this package: acados, its generated C code and opengen are the optional
``bench`` extra (``scripts/setup_env.sh --bench``). Generated code is built under ``.cache/peers/`` of the
checkout (gitignored), never in the tree.
"""
