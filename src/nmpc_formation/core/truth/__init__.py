"""What flies the vehicles: the point mass of the paper or a JSBSim aircraft behind an autopilot (``truth:`` key).

``make_truth(scenario)`` is the one place that chooses; everything else sees a ``Truth`` (base.py): states (V, 4)
[X, Y, V, gamma] and ``step(commands (V, 2) [a_T, a_N])``. jsbsim is imported only when a scenario flies it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ScenarioError
from ..scenario import Scenario
from ..scenario.aircraft import find_aircraft
from .base import POSE_COLUMNS, Truth
from .point_mass import PointMassTruth, WindPointMassTruth

__all__ = ["Truth", "PointMassTruth", "WindPointMassTruth", "make_truth", "POSE_COLUMNS"]


def make_truth(sc: Scenario, with_intruders: bool = False, seed: int | None = None) -> Truth:
    """The truth of scenario ``sc`` at its start (k = 0), as ``sc.truth.model`` says; ``with_intruders``: the
    scenario's intruders too, after the team (with jsbsim each one an aircraft of ``truth.aircraft`` trimmed at its
    own initial speed, behind its own autopilot); ``seed``: the
    flight's (its turbulence; None: ``sc.seed``), as ``run_scenario``'s."""
    if sc.truth.model == "point_mass" and sc.wind is not None:  # in moving air (core.truth.wind)
        if with_intruders and sc.intruders:
            init = np.concatenate([np.stack([sc.leader.initial] + [f.initial for f in sc.followers]),
                                   [x.initial for x in sc.intruders]])
            return WindPointMassTruth.from_scenario(sc, seed, init)
        return WindPointMassTruth.from_scenario(sc, seed)
    if sc.truth.model == "point_mass":
        if with_intruders and sc.intruders:
            team = PointMassTruth.from_scenario(sc)
            init = np.concatenate([team.states, [x.initial for x in sc.intruders]])
            return PointMassTruth(init, sc.controller.dt, sc.truth_substeps)
        return PointMassTruth.from_scenario(sc)
    if sc.truth.model == "jsbsim":
        from .jsbsim_truth import JsbsimTruth  # the FDM library only for the flights that use it

        base = None if sc.source == "<memory>" else Path(sc.source).parent
        aircraft = find_aircraft(sc.truth.aircraft, base)
        if aircraft is None:  # the loader checked it; the file may have gone since
            msg = f"scenario {sc.source}: key 'truth.aircraft' = {sc.truth.aircraft!r}: no such JSBSim aircraft"
            raise ScenarioError(msg)
        return JsbsimTruth.from_scenario(sc, aircraft, seed, with_intruders=with_intruders)
    msg = f"scenario {sc.source}: key 'truth.model' = {sc.truth.model!r}: must be point_mass or jsbsim"
    raise ScenarioError(msg)
