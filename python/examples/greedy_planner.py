"""A Python greedy planner entered into the paired comparison next to the built-in planners.

    python python/examples/greedy_planner.py [--seeds 10] [--jobs 2]

`BeliefGreedy` moves to the neighbouring cell with the most belief, preferring cells not yet
visited, and skips cells without a valid position (``observation.valid_position``) or that the
navigator found unreachable. It flies one mission, then the paired comparison (same worlds and
seeds, rows ``planner - lawnmower``), exactly as ``sarbox compare --sim 3d`` would with it.
"""

import argparse

import sarbox

MOVES = ((-1, 0), (0, -1), (1, 0), (0, 1))  # W, S, E, N: the paper's actions


class BeliefGreedy:
    """Adjacent cell of highest belief, unvisited first (the paper's Greedy, in Python)."""

    name = "py_greedy"

    def plan(self, obs):
        i, j = obs.cell
        belief, visited = obs.belief, obs.visited
        best = None
        for di, dj in MOVES:
            a, b = i + di, j + dj
            if not (0 <= a < obs.grid_n and 0 <= b < obs.grid_n) or (a, b) in obs.unreachable:
                continue
            if obs.valid_position(a, b) is None:  # no-fly up to h_max for the planner
                continue
            score = (not visited[b, a], belief[b, a])
            if best is None or score > best[0]:
                best = (score, (a, b))
        # No move at all raises: the mission records a fallback epoch (the lawnmower plans).
        if best is None:
            raise RuntimeError("boxed in")
        return [best[1]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="small")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=None)
    args = ap.parse_args()

    report = sarbox.run_mission(args.world, planner=BeliefGreedy(), seed=0)
    print(report.summary)
    print(f"fallback epochs: {report.fallback_epochs}\n")

    table = sarbox.compare([args.world], ["shrinking", "lawnmower", BeliefGreedy()], seeds=args.seeds, jobs=args.jobs)
    print(table.markdown)
    row = table.paired_row("py_greedy")
    if row:
        for name, d in row["metrics"]:
            if name in ("completeness", "latency_mean_s"):
                print(f"py_greedy - lawnmower, {name}: {d['mean_diff']} over {d['n']} pairs")


if __name__ == "__main__":
    main()
