"""Boundary costs of the Python layer (one core), for the README's figures.

    python python/bench/bench_boundary.py

1. Gym step overhead: wall time of ``env.step`` minus the time the Rust mission loop spent in
   that step (``env.last_rust_s``), and environment steps per second, for the 3D small world
   and the 2D surrogate.
2. One Python-planner call across the boundary with a belief of 400 (20 x 20) and 1600
   (40 x 40) cells: the planner reads the belief, the visited mask, and asks the airspace once
   (the mission's planner wall time per epoch, ``planner_time_s``, minus the Python body
   measured inside it).
"""

import os
import statistics
import time

import numpy as np

import sarbox
from sarbox.gym import Search2DEnv, SearchEnv

REPO = os.path.join(os.path.dirname(__file__), "..", "..")


def gym_overhead(env, episodes, label):
    walls, rusts, steps = [], [], 0
    t_all = time.perf_counter()
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        done = False
        while not done:
            t0 = time.perf_counter()
            obs, r, term, trunc, info = env.step(int(rng.integers(4)))
            walls.append(time.perf_counter() - t0)
            rusts.append(env.last_rust_s)
            steps += 1
            done = term or trunc
    total = time.perf_counter() - t_all
    over = [w - r for w, r in zip(walls, rusts)]
    print(f"{label}: {steps} steps, {steps / total:,.0f} steps/s; step wall median {statistics.median(walls) * 1e6:.1f} us, "
          f"Rust loop median {statistics.median(rusts) * 1e6:.1f} us, overhead median {statistics.median(over) * 1e6:.1f} us "
          f"(mean {statistics.mean(over) * 1e6:.1f} us)")


class Reader:
    """Reads everything a planner would and asks the airspace once; records its own body time."""

    name = "reader"

    def __init__(self):
        self.body = []

    def plan(self, obs):
        t0 = time.perf_counter()
        b = obs.belief
        v = obs.visited
        i, j = obs.cell
        obs.is_free(*obs.position)
        _ = b.sum() + v.sum()
        a = (i + 1, j) if i + 1 < obs.grid_n else (i - 1, j)
        self.body.append(time.perf_counter() - t0)
        return [a]


def boundary(grid_n):
    text = open(os.path.join(REPO, "worlds", "small.ron")).read()
    text = text.replace("map: (size_m: 100, grid_n: 10)", f"map: (size_m: {10 * grid_n}, grid_n: {grid_n})")
    world = sarbox.World.from_str(text, f"small_{grid_n}.ron")
    p = Reader()
    r = sarbox.run_mission(world, planner=p, seed=0, time_limit_s=300)
    calls = r.epochs["planner_time_s"]
    n = min(len(calls), len(p.body))
    cross = [c - b for c, b in zip(calls[:n], p.body[:n])]
    print(f"belief {grid_n * grid_n} cells: {n} calls; whole call median {statistics.median(calls) * 1e6:.1f} us, "
          f"Python body median {statistics.median(p.body) * 1e6:.1f} us, boundary (call - body) median "
          f"{statistics.median(cross) * 1e6:.1f} us")


if __name__ == "__main__":
    gym_overhead(SearchEnv("small"), 20, "3D Search-v0 (small)")
    gym_overhead(Search2DEnv("uniform"), 50, "2D Search2D-v0 (uniform)")
    boundary(20)
    boundary(40)
