"""The point-mass truth behind the Truth interface flies exactly as TeamTruth did before it moved (bit for bit)."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from nmpc_formation.core.dynamics import rk4_step
from nmpc_formation.core.scenario import Scenario
from nmpc_formation.core.scenario.model import TruthModel
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.truth import PointMassTruth, make_truth
from nmpc_formation.core.world import TeamTruth


class _OldTeamTruth:
    """core.world.TeamTruth as it was before core.truth (commit 5f17eee), verbatim but for the name."""

    def __init__(self, initial: NDArray[np.float64], dt: float, substeps: int = 1) -> None:
        self.states = np.array(initial, dtype=np.float64)
        self.dt = dt
        self.substeps = substeps
        self.k = 0

    def step(self, commands: NDArray[np.float64]) -> None:
        self.states = rk4_step(self.states, np.asarray(commands, dtype=np.float64), self.dt, self.substeps)
        self.k += 1


def test_make_truth_gives_the_point_mass_by_default_and_teamtruth_is_it(paper: Scenario) -> None:
    assert paper.truth == TruthModel("point_mass", "J3Cub", 300.0)
    assert isinstance(make_truth(paper), PointMassTruth)
    assert TeamTruth is PointMassTruth


def test_the_point_mass_truth_steps_bit_for_bit_as_the_old_one(paper: Scenario) -> None:
    rng = np.random.default_rng(7)
    for substeps in (1, 3):
        sc = dataclasses.replace(paper, truth_substeps=substeps)
        initial = np.stack([paper.leader.initial] + [f.initial for f in paper.followers])
        new, old = make_truth(sc), _OldTeamTruth(initial, paper.controller.dt, substeps)
        for k in range(200):
            cmd = rng.uniform(-20.0, 20.0, size=(3, 2))
            new.step(cmd)
            old.step(cmd)
            assert np.array_equal(new.states, old.states), (substeps, k)
        assert new.k == old.k == 200 and new.t == 200 * paper.controller.dt


def test_an_explicit_point_mass_block_flies_the_default_bit_for_bit(paper: Scenario) -> None:
    short = dataclasses.replace(paper, duration=20.0)
    explicit = dataclasses.replace(short, truth=TruthModel(model="point_mass", aircraft="c172p", altitude=1000.0))
    a, b = run_scenario(short, "nmpcf-m"), run_scenario(explicit, "nmpcf-m")
    assert np.array_equal(a.states, b.states) and np.array_equal(a.commands, b.commands)
    assert a.meta["truth"] == {"model": "point_mass"}
