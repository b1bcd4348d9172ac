"""Teams from Python: run_mission(world, drones=K) and a Python planner told the other drones' plans."""

import pytest

import sarbox


class Spread:
    """Hops to a neighbour cell, preferring cells outside the other drones' plans, then unvisited,
    then more belief; records what it was told and what it chose."""

    name = "spread"

    def __init__(self):
        self.calls = []  # (drone, drones, {other drone: its cells}, own plan)
        self.last = {}  # drone -> its last plan

    def plan(self, obs):
        others = {o["drone"]: [tuple(c) for c in o["cells"]] for o in obs.others}
        claimed = {c for cells in others.values() for c in cells}
        i, j = obs.cell
        options = []
        for di, dj in ((1, 0), (0, 1), (-1, 0), (0, -1)):
            a, c = i + di, j + dj
            if 0 <= a < obs.grid_n and 0 <= c < obs.grid_n and obs.valid_position(a, c) is not None:
                options.append(((a, c) in claimed, bool(obs.visited[c, a]), -float(obs.belief[c, a]), (a, c)))
        plan = [min(options)[3]] if options else [(i, j)]
        self.calls.append((obs.drone, obs.drones, others, plan))
        self.last[obs.drone] = plan
        return plan


def test_a_python_planner_flies_a_team_and_sees_the_other_drones_plan(small):
    p = Spread()
    r = sarbox.run_mission(small, planner=p, seed=1, drones=2, time_limit_s=60)
    assert isinstance(r, sarbox.TeamReport)
    assert (r.drones, len(r.members), r.planner) == (2, 2, "spread")
    assert [m.planner for m in r.members] == ["spread", "spread"]
    assert all(len(m.epoch_cells) > 0 for m in r.members), "both drones planned"
    assert len(r.distance_per_drone_m) == len(r.planning_s_per_drone) == 2
    assert r.violations == sum(len(m.violations) for m in r.members) + len(r.separation_breaches)
    # Replay the calls: each drone is told exactly the other's last plan, once it has one.
    last = {}
    told = 0
    for drone, drones, others, plan in p.calls:
        assert drones == 2 and drone in (0, 1)
        other = 1 - drone
        if other in last:
            assert others == {other: last[other]}, "the other drone's current plan"
            told += 1
        else:
            assert others == {}
        last[drone] = plan
    assert told >= 2 and {c[0] for c in p.calls} == {0, 1}
    # What a drone flew is what it planned: its epochs' cells are its calls' plans.
    for k, m in enumerate(r.members):
        assert m.epoch_cells == [plan for d, _, _, plan in p.calls if d == k][: len(m.epoch_cells)]


def test_a_team_of_one_is_the_single_mission(small):
    a = sarbox.run_mission(small, seed=3)
    t = sarbox.run_mission(small, seed=3, drones=1)
    assert t.drones == 1 and t.separation_breaches == []
    strip = lambda d: {k: v for k, v in d.items() if k != "timing"} | {
        "epochs": [{**e, "stats": {**e["stats"], "time_s": 0}} for e in d["epochs"]]
    }
    assert strip(t.members[0].data) == strip(a.data)
    assert t.cop == a.cop


def test_team_size_and_team_planner_are_checked(small):
    with pytest.raises(ValueError, match="1 to 8"):
        sarbox.run_mission(small, drones=9)
    with pytest.raises(ValueError, match="team planners: coordinated"):
        sarbox.run_mission(small, planner="shrinking", drones=2)
