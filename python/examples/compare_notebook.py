"""Notebook-style tour: a random agent in the Gymnasium environment, the built-in planners in
the paired comparison, and a plot of the comparison (matplotlib, if installed).

    python python/examples/compare_notebook.py [--seeds 6] [--out comparison.png]

Each "cell" below is a block you can paste into a notebook.
"""

import argparse

import gymnasium
import numpy as np

import sarbox
import sarbox.gym  # noqa: F401  registers sarbox/Search-v0 and sarbox/Search2D-v0

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--world", default="small")
ap.add_argument("--seeds", type=int, default=6)
ap.add_argument("--out", default="comparison.png")
args = ap.parse_args()

# %% 1. A random agent in the 3D environment: one step = one decision epoch (W/S/E/N).
env = gymnasium.make("sarbox/Search-v0", world=args.world)
random_completeness = []
for seed in range(args.seeds):
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    total, done = 0.0, False
    while not done:
        # Sample among the moves that go somewhere (info["action_mask"]).
        allowed = np.flatnonzero(info["action_mask"]) if info["action_mask"].any() else np.arange(4)
        obs, reward, terminated, truncated, info = env.step(int(rng.choice(allowed)))
        total += reward
        done = terminated or truncated
    random_completeness.append(info["cop"]["completeness"])
    print(f"random agent, seed {seed}: return {total:.3f}, {info['epochs']} epochs, "
          f"completeness {info['cop']['completeness']:.2f}, ended by {info['end']}")

# %% 2. The built-in planners, paired on the same seeds (as `sarbox compare --sim 3d`).
table = sarbox.compare([args.world], ["shrinking", "mcts", "lawnmower", "greedy"], seeds=args.seeds)
print(table.markdown)

# %% 3. Plot completeness and latency per planner, with the random agent beside them.
arms = ["shrinking", "mcts", "lawnmower", "greedy"]
completeness = {a: [r["completeness"] for r in table.records if r["arm"] == a] for a in arms}
completeness["random agent"] = random_completeness
latency = {a: [r["latency_mean_s"] for r in table.records if r["arm"] == a] for a in arms}
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: pip install matplotlib for the figure (the tables are above)")
else:
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    names = list(completeness)
    ax1.bar(names, [np.mean(completeness[n]) for n in names],
            yerr=[np.std(completeness[n]) / max(1, np.sqrt(len(completeness[n]))) for n in names], capsize=4)
    ax1.set_ylim(0, 1)
    ax1.set_ylabel("COP completeness (mean ± SE)")
    ax2.bar(arms, [np.mean(latency[a]) for a in arms],
            yerr=[np.std(latency[a]) / np.sqrt(len(latency[a])) for a in arms], capsize=4)
    ax2.set_ylabel("mean reporting latency, s")
    fig.suptitle(f"{args.world}: {args.seeds} paired seeds")
    for ax in (ax1, ax2):
        ax.tick_params(axis="x", rotation=20)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"figure: {args.out}")
