"""Fault-injection tools for the reliability tests (RELIABILITY.md): process launching, a one-follower
lockstep harness, invalid-message mutations, a measurement-blanking relay and a rogue intent publisher."""
