"""Stubs of the native module ``sarbox._sarbox`` (pyo3, ``python/src/``): worlds, whole missions,
the paired 3D comparison, the Python-planner observation and the step-wise gym sessions.

Results come back as JSON text; :mod:`sarbox` parses them into typed objects.
"""

import os
from typing import Any, Dict, Iterable, List, Optional, Tuple, Union, final

import numpy as np
import numpy.typing as npt

from .typing import HeightParams, OtherPlan, PlannerLike, WorldIssue

__all__ = [
    "WorldError",
    "MissionError",
    "VERSION",
    "World",
    "Observation",
    "Session3d",
    "Session2d",
    "run_mission_json",
    "compare_json",
    "run_team_json",
    "planner_names",
]

#: The sarbox version that built the module.
VERSION: str

#: A world argument: a World, a bundled name or a path to a RON file.
_WorldArg = Union[World, str, os.PathLike[str]]

#: What a session's ``reset`` / ``step`` returns: (belief as float32 bytes, visited as uint8
#: bytes, pose (x, y, z, yaw), reward, terminated, truncated, info).
_SessionStep = Tuple[bytes, bytes, Tuple[float, float, float, float], float, bool, bool, Dict[str, Any]]

class WorldError(ValueError):
    """A world sarbox refuses; ``str(e)`` is ``sarbox check``'s message."""

    #: The file (or source name) of the world.
    file: Optional[str]
    #: Line of the first issue (None when unknown).
    line: Optional[int]
    #: Column of the first issue (None when unknown).
    column: Optional[int]
    #: Field path of the first issue.
    field: Optional[str]
    #: Field paths of every issue.
    fields: List[str]
    #: Every issue: field, message, line, column.
    issues: List[WorldIssue]

class MissionError(RuntimeError):
    """A mission or experiment that cannot be flown (bad options, planner config, ...)."""

@final
class World:
    """A validated sarbox world, loaded from a file, a bundled name or RON text."""

    @staticmethod
    def load(path: Union[str, os.PathLike[str]]) -> World:
        """Reads, parses and validates a world file."""
    @staticmethod
    def bundled(name: str) -> World:
        """A bundled world by name."""
    @staticmethod
    def from_str(text: str, source_name: str = "<string>") -> World:
        """A world from RON text; ``source_name`` names it in error messages."""
    @staticmethod
    def bundled_names() -> List[str]:
        """Names of the bundled worlds, sorted."""
    def check(self) -> str:
        """What ``sarbox check`` checks beyond loading; its one-line summary, or WorldError."""
    @property
    def name(self) -> str:
        """The world's name."""
    @property
    def source(self) -> str:
        """What it was loaded from (path, bundled name or source name)."""
    @property
    def description(self) -> str:
        """One-line description."""
    @property
    def grid_n(self) -> int:
        """Cells per side of the planning grid (N)."""
    @property
    def size_m(self) -> float:
        """Map side, metres (L)."""
    @property
    def cell_size_m(self) -> float:
        """Cell side, metres."""
    @property
    def time_limit_s(self) -> float:
        """Mission time limit, seconds."""
    @property
    def expected_targets(self) -> int:
        """Number of targets of interest the mission looks for."""
    @property
    def planner(self) -> str:
        """The planner the world file names."""
    @property
    def height(self) -> HeightParams:
        """The height adjustment's settings."""
    def prior(self) -> List[float]:
        """The prior belief per cell, row-major (index j * N + i)."""
    def to_ron(self) -> str:
        """The world as pretty RON (readable back with ``World.from_str``)."""

@final
class Observation:
    """What a Python planner sees at a decision epoch (valid during its ``plan`` call)."""

    @property
    def time_s(self) -> float:
        """Mission time, seconds."""
    @property
    def drone(self) -> int:
        """The drone this observation is for, counted from 0 (0 in a single mission)."""
    @property
    def drones(self) -> int:
        """Drones in the team (1 in a single mission)."""
    @property
    def others(self) -> List[OtherPlan]:
        """The other drones' last plans (empty when alone)."""
    @property
    def targets_remaining(self) -> int:
        """Targets of interest still to be found."""
    @property
    def position(self) -> Tuple[float, float, float]:
        """The drone's position (x east, y north, z up), metres."""
    @property
    def cell(self) -> Optional[Tuple[int, int]]:
        """The drone's cell (i, j)."""
    @property
    def grid_n(self) -> int:
        """Cells per side (N)."""
    @property
    def size_m(self) -> float:
        """Map side, metres."""
    @property
    def cell_size_m(self) -> float:
        """Cell side, metres."""
    @property
    def belief(self) -> npt.NDArray[np.float64]:
        """The belief as an (N, N) array: ``belief[j, i]`` is cell (i, j)."""
    @property
    def visited(self) -> npt.NDArray[np.bool_]:
        """Cells visited so far as an (N, N) bool array, indexed like ``belief``."""
    @property
    def unreachable(self) -> List[Tuple[int, int]]:
        """Cells the navigator found unreachable."""
    def is_free(self, x: float, y: float, z: float) -> bool:
        """True when a drone-sized ball at (x, y, z) touches nothing active now."""
    def valid_position(self, i: int, j: int) -> Optional[Tuple[float, float, float]]:
        """The waypoint a plan step into cell (i, j) flies to, or None when no-fly."""
    def cell_of(self, x: float, y: float) -> Optional[Tuple[int, int]]:
        """The cell holding (x, y), or None outside the map."""
    def center(self, i: int, j: int) -> Tuple[float, float]:
        """The centre (x, y) of cell (i, j), metres."""

@final
class Session3d:
    """The 3D session behind ``sarbox/Search-v0``."""

    def __new__(
        cls,
        world: _WorldArg,
        time_limit_s: Optional[float] = None,
        alpha: Optional[float] = None,
        planning_cost: Optional[str] = None,
    ) -> Session3d:
        """Sets ``world`` up; ``time_limit_s`` and ``planning_cost`` override the world's."""
    def reset(self, seed: int) -> _SessionStep:
        """Starts an episode with ``seed``."""
    def step(self, action: int) -> _SessionStep:
        """Takes action 0..4 (W, S, E, N)."""
    def close(self) -> None:
        """Ends the running episode (if any)."""
    @property
    def last_rust_s(self) -> float:
        """Wall seconds the Rust loop spent on the last step."""
    @property
    def grid_n(self) -> int:
        """Cells per side."""
    @property
    def size_m(self) -> float:
        """Map side, metres."""
    @property
    def h_max_m(self) -> float:
        """Highest flight height of the height adjustment, metres."""
    @property
    def time_limit_s(self) -> float:
        """Mission time limit, seconds."""
    @property
    def alpha(self) -> float:
        """Token weight alpha of the reward."""
    @property
    def expected_targets(self) -> int:
        """Targets the mission looks for."""
    @property
    def world_name(self) -> str:
        """The world's name."""

@final
class Session2d:
    """The 2D session behind ``sarbox/Search2D-v0``."""

    def __new__(
        cls,
        belief: str = "one_peak",
        targets: int = 1,
        epoch_limit: int = 100,
        alpha: Optional[float] = None,
        p_detect: float = 1.0,
    ) -> Session2d:
        """The paper's 2D scenario with prior ``belief``, ``targets`` and an ``epoch_limit``."""
    def reset(self, seed: int) -> _SessionStep:
        """Starts an episode with ``seed`` (it places the hidden targets)."""
    def step(self, action: int) -> _SessionStep:
        """Takes action 0..4 (W, S, E, N)."""
    def close(self) -> None:
        """Ends the running episode (if any)."""
    @property
    def last_rust_s(self) -> float:
        """Wall seconds the Rust loop spent on the last step."""
    @property
    def grid_n(self) -> int:
        """Cells per side."""
    @property
    def size_m(self) -> float:
        """Map side, metres."""
    @property
    def h_max_m(self) -> float:
        """Highest flight height, metres."""
    @property
    def epoch_limit(self) -> int:
        """The decision-epoch limit."""
    @property
    def alpha(self) -> float:
        """Token weight alpha of the reward."""
    @property
    def expected_targets(self) -> int:
        """Hidden targets per episode."""

def run_mission_json(
    world: _WorldArg, planner: PlannerLike = None, seed: int = 0, **options: Any
) -> Tuple[str, str, List[Optional[str]]]:
    """Flies one mission; returns (report JSON, summary.txt, each epoch's fallback reason)."""

def compare_json(
    worlds: Iterable[_WorldArg],
    planners: Iterable[PlannerLike],
    seeds: int,
    jobs: Optional[int] = None,
    baseline: str = "lawnmower",
    seed_base: int = 0,
    iterations: Optional[int] = None,
    planning_cost: Optional[str] = None,
) -> Tuple[str, str, str, str, str]:
    """The paired 3D comparison: (records JSON lines, summary.md, table JSON, summary.csv, paired.csv)."""

def run_team_json(
    world: _WorldArg, drones: int, planner: PlannerLike = None, seed: int = 0, **options: Any
) -> Tuple[str, str, List[List[Optional[str]]], List[float]]:
    """Flies a team; returns (team report JSON, summary, each drone's fallback reasons, each drone's planner time)."""

def planner_names() -> List[str]:
    """Names of the built-in planners."""
