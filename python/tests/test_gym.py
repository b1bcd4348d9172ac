"""The Gymnasium environments: the checker, seeded episodes, the paper's reward, and equality with a mission."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sarbox
import sarbox.gym  # noqa: F401  (registers the environments)
from sarbox.gym import Search2DEnv, SearchEnv


def rollout(env, seed, policy, limit=10_000):
    obs, info = env.reset(seed=seed)
    steps = [(obs, 0.0, False, False, info)]
    for k in range(limit):
        out = env.step(policy(k, obs, steps[-1][4]))
        steps.append(out)
        if out[2] or out[3]:
            break
    return steps


def first_valid(k, obs, info):
    """Deterministic and independent of float precision: the k-th rotation of E, N, W, S, first move allowed."""
    order = [2, 3, 0, 1]
    mask = info["action_mask"]
    for a in order[k % 4:] + order[: k % 4]:
        if mask[a]:
            return a
    return 0


def sweeper(k, obs, info):
    """A boustrophedon from the drone's exact cell and the action mask only (no floats): east
    along even rows, west along odd ones, north at the row's end; exact in both loops."""
    i, j = info["cell"]
    mask = info["action_mask"]
    along = 2 if j % 2 == 0 else 0
    for a in (along, 3, 2 - along, 1):
        if mask[a]:
            return a
    return 0


def same(a, b):
    (oa, ra, ta, ua, ia), (ob, rb, tb, ub, ib) = a, b
    return all(np.array_equal(oa[k], ob[k]) for k in oa) and (ra, ta, ua) == (rb, tb, ub) and ia.keys() == ib.keys()


@pytest.mark.parametrize("env_id", ["sarbox/Search-v0", "sarbox/Search2D-v0"])
def test_check_env_passes(env_id):
    env = gymnasium.make(env_id)
    check_env(env.unwrapped)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert env.action_space == gymnasium.spaces.Discrete(4)


def test_same_seed_same_episode():
    env = SearchEnv("small")
    rng_policy = lambda seed: (lambda k, o, i: int(np.random.default_rng(seed + k).integers(4)))
    a = rollout(env, 7, rng_policy(1))
    b = rollout(env, 7, rng_policy(1))
    assert len(a) == len(b) > 2
    assert all(same(x, y) for x, y in zip(a, b))
    assert a[-1][2] or a[-1][3]


def test_unseeded_resets_follow_the_env_seed():
    env = SearchEnv("small", time_limit_s=20)
    _, i1 = env.reset(seed=11)
    _, i2 = env.reset()
    _, i3 = env.reset(seed=11)
    _, i4 = env.reset()
    assert i1["seed"] == 11 and i2["seed"] == i4["seed"] != 11


def test_episode_is_the_mission_flown_by_the_same_moves(small):
    """A Python planner making the agent's moves in run_mission flies the same mission."""

    class Mover:
        name = "mover"

        def __init__(self):
            self.k = 0

        def plan(self, obs):
            i, j = obs.cell
            moves = [(-1, 0), (0, -1), (1, 0), (0, 1)]  # W, S, E, N
            mask = []
            for di, dj in moves:
                a, c = i + di, j + dj
                ok = 0 <= a < obs.grid_n and 0 <= c < obs.grid_n and (a, c) not in obs.unreachable
                mask.append(1 if ok and obs.valid_position(a, c) is not None else 0)
            act = sweeper(self.k, None, {"action_mask": mask, "cell": obs.cell})
            self.k += 1
            return [(i + moves[act][0], j + moves[act][1])]

    r = sarbox.run_mission(small, planner=Mover(), seed=4)
    steps = rollout(SearchEnv(small), 4, sweeper)
    last = steps[-1][4]
    assert last["found"] >= 1, "a mission that finds something"
    assert last["cop"] == r.cop
    assert len(steps) - 1 == len(r.epoch_cells)
    assert last["time_s"] == r.duration_s
    assert last["end"] == r.end in sarbox.END_REASONS_3D


def test_reward_terminated_and_info():
    steps = rollout(SearchEnv("small"), 4, sweeper)
    obs, _, terminated, truncated, info = steps[-1]
    rewards = np.array([s[1] for s in steps[1:]])
    assert info["found"] == info["cop"]["found"] >= 1
    assert terminated == (info["end"] == "all_reported") == (info["found"] == 2) != truncated
    # R_target: 1 per target found; R_token: alpha x normalised belief of a new cell, below 1.
    assert int(np.floor(rewards).sum()) == info["found"]
    tokens = rewards - np.floor(rewards)
    assert np.count_nonzero(tokens > 0) >= 5, "first visits under the uniform prior pay the token"
    assert 0 <= info["completeness"] <= 1
    assert obs["visited"].sum() >= 5


def test_time_limit_truncates_and_bad_actions_raise():
    env = SearchEnv("small", time_limit_s=8)
    steps = rollout(env, 0, first_valid)
    assert steps[-1][3] and not steps[-1][2] and steps[-1][4]["end"] == "time_limit" == sarbox.TIME_LIMIT
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(7)


def test_blocked_action_holds_position():
    env = SearchEnv("small")
    obs, info = env.reset(seed=0)
    blocked = int(np.flatnonzero(info["action_mask"] == 0)[0])  # the start is in the SW corner
    obs2, r, *_ , info2 = env.step(blocked)
    assert r == 0.0
    assert np.allclose(obs2["pose"][:3], obs["pose"][:3], atol=0.05)
    assert info2["time_s"] > info["time_s"]


def test_search2d_rewards_and_reproducibility():
    env = Search2DEnv("uniform", epoch_limit=100)
    policy = sweeper
    a = rollout(env, 3, policy)
    b = rollout(env, 3, policy)
    assert len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    obs, _, terminated, truncated, info = a[-1]
    rewards = np.array([s[1] for s in a[1:]])
    assert int(np.floor(rewards).sum()) == info["found"]
    if terminated:
        assert info["end"] == "all_found" and info["found"] == 1
    else:
        assert truncated and info["epochs"] == 100 and info["end"] == "epoch_limit"
    assert np.count_nonzero(rewards - np.floor(rewards) > 0) >= 5
    # Every step entered a new cell or was refused: visited cells = 1 + new cells entered.
    assert obs["visited"].sum() >= np.count_nonzero(rewards > 0)
