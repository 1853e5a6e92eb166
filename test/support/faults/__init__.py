"""Fault-injection tools for the reliability tests (RELIABILITY.md): whole formations started with the launcher's
process library (``launch``), a one-follower lockstep harness, invalid-message mutations, a measurement-blanking
relay and a rogue intent publisher."""
