"""A follower's polar JointState as CDR bytes, both ways, with the bytes that never change cached.

Everything of a follower's polar message but its stamp and its floats is fixed: the frame and the 2M joint names
(``codec.polar_names``), the counts, the padding. ``PolarCdr`` keeps those bytes from one ``step_cdr.polar_cdr``
call: writing is then a join of byte strings, and reading compares the fixed bytes (one memcmp) and views the
floats, instead of walking 2M strings (rclpy: a Python list of names and two arrays built per message). A message
that is not exactly that layout (another writer, names reordered, no velocities, big-endian) is not read here:
``decode`` returns None and the caller reads it the general way (``step_cdr.joint_state_view`` and
``codec.polar_rows_from_msg``), with every check and its message.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .codec import Stamp, dt_ns
from .step_cdr import polar_cdr

__all__ = ["PolarCdr"]

_STAMP = struct.Struct("<iI")


class PolarCdr:
    """The polar message of one follower that measures ``others`` (M vehicles, in order)."""

    def __init__(self, others: Sequence[str]) -> None:
        self.m = len(others)
        m2 = 2 * self.m
        t = polar_cdr(0, 1.0, list(others), np.zeros((self.m, 4)))
        self.size = len(t)
        self.pos_at = self.size - 16 * m2 - 12  # then: velocity count + 4 B pad, velocities, effort count (0)
        self.vel_at = self.pos_at + 8 * m2 + 8
        if self.m == 0 or (self.pos_at - 4) % 8:  # (not the layout above: every message the general way)
            self.size = -1
        self.enc, self.head = t[:4], t[12:self.pos_at]
        self.mid, self.tail = t[self.vel_at - 8:self.vel_at], t[-4:]

    def encode(self, k: int, dt: float, polar: NDArray[np.float64]) -> bytes:
        """``step_cdr.polar_cdr(k, dt, others, polar)``, byte for byte: (M, 4) [rho, lambda, rho_dot, lambda_dot]."""
        p = np.asarray(polar, dtype=np.float64)
        if self.size < 0 or p.shape != (self.m, 4):
            raise ValueError(f"polar {p.shape}: must be ({self.m}, 4)")
        ns = k * dt_ns(dt)
        return b"".join((self.enc, _STAMP.pack(ns // 1_000_000_000, ns % 1_000_000_000), self.head,
                         np.ascontiguousarray(p[:, :2]).tobytes(), self.mid, np.ascontiguousarray(p[:, 2:]).tobytes(),
                         self.tail))

    def decode(self, data: bytes) -> tuple[Stamp, NDArray[np.float64]] | None:
        """(header stamp, polar (M, 4) in the order of ``others``) of a message in exactly this layout, else None."""
        if (len(data) != self.size or data[:4] != self.enc or data[12:self.pos_at] != self.head
                or data[self.vel_at - 8:self.vel_at] != self.mid or data[-4:] != self.tail):
            return None
        sec, nsec = _STAMP.unpack_from(data, 4)
        m2 = 2 * self.m
        polar = np.empty((self.m, 4))
        polar[:, :2] = np.frombuffer(data, "<f8", m2, self.pos_at).reshape(self.m, 2)
        polar[:, 2:] = np.frombuffer(data, "<f8", m2, self.vel_at).reshape(self.m, 2)
        return Stamp(sec, nsec), polar
