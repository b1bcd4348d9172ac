"""Typed use of the sarbox API: `mypy --strict` must accept this file against the installed
package (its `py.typed`, stubs and annotations), and `test_typing.py` runs it, so the types
and the values they describe agree."""

from __future__ import annotations

from typing import List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

import sarbox
import sarbox.gym
from sarbox.typing import CopMetrics, EndReason, EndReason3d, PairedRow, RunRecord, StepInfo


class East:
    """A Python planner: one cell east, else hold the drone's cell."""

    name = "east"

    def plan(self, obs: sarbox.Observation) -> Sequence[Tuple[int, int]]:
        cell = obs.cell
        assert cell is not None
        i, j = cell
        belief: npt.NDArray[np.float64] = obs.belief
        assert belief.shape == (obs.grid_n, obs.grid_n)
        return [(min(i + 1, obs.grid_n - 1), j)]


def mission() -> Tuple[EndReason3d, Optional[float], int]:
    world: sarbox.World = sarbox.World.bundled("small")
    planner: sarbox.Planner = East()
    r: sarbox.MissionReport = sarbox.run_mission(world, planner=planner, seed=1, time_limit_s=20.0)
    cop: CopMetrics = r.cop
    completeness: Optional[float] = cop["completeness"]
    found: int = cop["found"]
    end: EndReason3d = r.end
    assert end in sarbox.END_REASONS_3D
    times: npt.NDArray[np.float64] = r.epochs["t_s"]
    assert len(times) == len(r.epoch_cells)
    for rep in r.reports:
        cls: str = rep["class"]
        assert cls
    return end, completeness, found


def comparison() -> List[RunRecord]:
    c: sarbox.Comparison = sarbox.compare(["small"], ["greedy", "lawnmower"], seeds=1, jobs=1, iterations=20)
    records: List[RunRecord] = c.records
    row: Optional[PairedRow] = c.paired_row("greedy")
    assert row is not None
    for name, stats in row["metrics"]:
        assert isinstance(name, str) and stats["n"] >= 0
    return records


def episode() -> EndReason:
    env = sarbox.gym.Search2DEnv("uniform", epoch_limit=5)
    obs, info = env.reset(seed=0)
    belief: npt.NDArray[np.float32] = obs["belief"]
    assert belief.dtype == np.float32
    step_info: StepInfo = info
    while "end" not in step_info:
        _, _, _, _, step_info = env.step(2)
    end: EndReason = step_info["end"]
    assert end in sarbox.END_REASONS_2D
    return end


if __name__ == "__main__":
    print(mission(), len(comparison()), episode())


def team() -> Tuple[int, Optional[float], int]:
    """A team of two: the overload gives a TeamReport, whose planner sees the others' plans."""
    r: sarbox.TeamReport = sarbox.run_mission("small", planner=East(), seed=1, drones=2, time_limit_s=20.0)
    breaches: List[sarbox.SeparationBreach] = r.separation_breaches
    one: sarbox.MissionReport = sarbox.run_mission("small", seed=1)
    return r.drones, r.cop["completeness"], len(breaches) + len(one.epoch_cells) * 0
