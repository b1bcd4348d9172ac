"""Gymnasium environments on sarbox: ``sarbox/Search-v0`` (the 3D sandbox) and
``sarbox/Search2D-v0`` (the paper's 2D surrogate), registered when this module is imported.

    >>> import gymnasium, sarbox.gym
    >>> env = gymnasium.make("sarbox/Search-v0", world="small")
    >>> obs, info = env.reset(seed=0)

One ``step`` is one decision epoch of the paper's POMDP. Actions (``Discrete(4)``): 0 = West,
1 = South, 2 = East, 3 = North: fly to the valid position of the neighbouring cell (height
adjustment, then the free lattice point closest to the drone) through the navigator and the
3D sandbox; the Rust mission loop flies, referees, senses and updates the belief until the
next decision. An action into no cell (off the map, no-fly up to h_max, unreachable) keeps the
drone where it is for that epoch; ``info["action_mask"]`` says which actions move.

Observation (``Dict``): ``belief`` (N x N float32 occupancy probabilities, ``belief[j, i]`` is
cell (i, j)), ``pose`` (x, y, z, yaw as float32: metres, radians from east; 2D: yaw 0),
``visited`` (N x N ``MultiBinary``).

Reward: the paper's R = R_target + alpha * R_token: 1 per target newly found in the step
(3D: its first correct COP report, scored against the ground truth), plus alpha times the
normalised belief of the entered cell on its first visit (alpha: the world planner's token
weight unless given). ``terminated`` when every target is reported (2D: found), ``truncated``
at the mission time limit (2D: the epoch limit). ``info``: time_s, epochs, found, reported,
targets_remaining, action_mask, and in 3D the COP metrics so far (completeness, accuracy,
latency_mean_s, found_share, reports); at the end also ``end`` and, in 3D, ``cop`` (the
whole ``cop.json`` dict); :class:`sarbox.typing.StepInfo` lists them. ``info["end"]`` is
``"all_reported"`` or ``"time_limit"`` in 3D (:data:`sarbox.END_REASONS_3D`) and
``"all_found"`` or ``"epoch_limit"`` in 2D (:data:`sarbox.END_REASONS_2D`).

Determinism: ``reset(seed=s)`` flies the mission ``run_mission(world, seed=s)`` would fly, with
the agent choosing the moves; the same seed and actions give the same episode.
"""

from __future__ import annotations

import json
import math
from typing import Any, Dict, Optional, Tuple, Union, cast

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from . import _sarbox
from .typing import StepInfo, WorldLike

__all__ = ["SearchEnv", "Search2DEnv", "ACTIONS", "Action", "Obs", "StepResult"]

#: Action names in action-id order (the paper's W, S, E, N).
ACTIONS: Tuple[str, ...] = ("W", "S", "E", "N")

#: An observation: ``belief`` (N x N float32), ``pose`` (x, y, z, yaw float32), ``visited``
#: (N x N int8).
Obs = Dict[str, npt.NDArray[Any]]
#: An action: 0 = West, 1 = South, 2 = East, 3 = North (an int or a numpy integer).
Action = Union[int, "np.integer[Any]"]
#: What ``step`` returns: (observation, reward, terminated, truncated, info).
StepResult = Tuple[Obs, float, bool, bool, StepInfo]


class _SessionEnv(gymnasium.Env[Obs, Action]):
    """The common part: spaces, seeding and conversion of the native session's tuples."""

    metadata: Dict[str, Any] = {"render_modes": []}

    def __init__(self, session: Union[_sarbox.Session3d, _sarbox.Session2d], z_max_m: float):
        super().__init__()
        self._session = session
        n = int(session.grid_n)
        self._n = n
        size = float(session.size_m)
        self._pose_low = np.array([0.0, 0.0, 0.0, -math.pi], dtype=np.float32)
        self._pose_high = np.array([size, size, z_max_m, math.pi], dtype=np.float32)
        # gymnasium types a Dict space's elements as dicts of spaces; its samples are arrays.
        self.observation_space = cast(
            "spaces.Space[Obs]",
            spaces.Dict(
                {
                    "belief": spaces.Box(0.0, 1.0, shape=(n, n), dtype=np.float32),
                    "pose": spaces.Box(self._pose_low, self._pose_high, dtype=np.float32),
                    "visited": spaces.MultiBinary((n, n)),
                }
            ),
        )
        self.action_space = spaces.Discrete(4)

    def _convert(self, parts: Tuple[bytes, bytes, Tuple[float, float, float, float], float, bool, bool, Dict[str, Any]]) -> StepResult:
        belief_b, visited_b, pose, reward, terminated, truncated, raw = parts
        n = self._n
        belief = np.clip(np.frombuffer(belief_b, dtype=np.float32).reshape(n, n), 0.0, 1.0)
        visited = np.frombuffer(visited_b, dtype=np.int8).reshape(n, n).copy()
        x, y, z, yaw = pose
        yaw = (yaw + math.pi) % (2.0 * math.pi) - math.pi
        pose_a = np.clip(np.array([x, y, z, yaw], dtype=np.float32), self._pose_low, self._pose_high)
        raw["action_mask"] = np.array(raw["action_mask"], dtype=np.int8)
        if "cop_json" in raw:
            raw["cop"] = json.loads(raw.pop("cop_json"))
        info = cast(StepInfo, raw)
        obs: Obs = {"belief": belief, "pose": pose_a, "visited": visited}
        return obs, float(reward), bool(terminated), bool(truncated), info

    # `info` is narrowed from gymnasium's dict[str, Any] to the StepInfo it always is.
    def reset(  # type: ignore[override]
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[Obs, StepInfo]:
        """Starts an episode: the mission seed is ``seed``, or drawn from ``self.np_random``."""
        super().reset(seed=seed)
        mission_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**63 - 1))
        obs, _, _, _, info = self._convert(self._session.reset(mission_seed))
        info["seed"] = mission_seed
        return obs, info

    def step(self, action: Action) -> StepResult:  # type: ignore[override]
        """One decision epoch: fly to the neighbouring cell ``action`` (0 W, 1 S, 2 E, 3 N)."""
        return self._convert(self._session.step(int(action)))

    @property
    def last_rust_s(self) -> float:
        """Wall seconds the Rust loop spent in the last step (the rest of a step is overhead)."""
        return float(self._session.last_rust_s)

    def close(self) -> None:
        """Ends the running episode."""
        self._session.close()
        super().close()


class SearchEnv(_SessionEnv):
    """The 3D search mission as a Gymnasium environment (``sarbox/Search-v0``).

    ``world``: a :class:`sarbox.World`, bundled name or path (default ``small``);
    ``time_limit_s`` shortens (or lengthens) the mission; ``alpha`` is the token weight;
    ``planning_cost`` as ``run_mission``'s (default: the world's clock).
    """

    def __init__(
        self,
        world: WorldLike = "small",
        time_limit_s: Optional[float] = None,
        alpha: Optional[float] = None,
        planning_cost: Optional[str] = None,
        render_mode: Optional[str] = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError("SearchEnv has no render modes; plot a run_mission report instead")
        session = _sarbox.Session3d(world, time_limit_s, alpha, planning_cost)
        # The navigator may climb over the highest cell height to pass an obstacle: leave room.
        super().__init__(session, z_max_m=float(session.h_max_m) + 100.0)


class Search2DEnv(_SessionEnv):
    """The paper's 2D surrogate as a Gymnasium environment (``sarbox/Search2D-v0``).

    ``belief``: ``uniform``, ``one_peak`` or ``three_peaks``; ``targets`` hidden per episode
    (placed by the seed from the belief); ``epoch_limit`` decision epochs (paper: 100).
    """

    def __init__(
        self,
        belief: str = "one_peak",
        targets: int = 1,
        epoch_limit: int = 100,
        alpha: Optional[float] = None,
        p_detect: float = 1.0,
        render_mode: Optional[str] = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError("Search2DEnv has no render modes")
        session = _sarbox.Session2d(belief, int(targets), int(epoch_limit), alpha, float(p_detect))
        super().__init__(session, z_max_m=float(session.h_max_m))


def _register() -> None:
    for env_id, entry in (("sarbox/Search-v0", "sarbox.gym:SearchEnv"), ("sarbox/Search2D-v0", "sarbox.gym:Search2DEnv")):
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry)


_register()
