"""sarbox from Python: UAV search-and-rescue missions planned by Shrinking POMCP and its
baselines, flown in sarbox's deterministic 3D sandbox, with the Rust core doing the work.

    >>> import sarbox
    >>> world = sarbox.World.bundled("small")
    >>> report = sarbox.run_mission(world, seed=3)
    >>> report.cop["completeness"], report.trajectory.shape       # doctest: +SKIP
    >>> table = sarbox.compare(["small"], ["shrinking", "lawnmower"], seeds=4, jobs=2)
    >>> print(table.markdown)                                      # doctest: +SKIP

Python planners: any object with ``plan(observation) -> list of (i, j) cells`` (see
:class:`Observation`) flies a mission with :func:`run_mission` and enters :func:`compare`
next to the built-in planners. The Gymnasium environments are in :mod:`sarbox.gym`.
Names follow the Rust ones (``MissionReport``, ``cop``, ``epochs``, ``Compare3dSpec`` fields).

Typed: the package ships ``py.typed`` and stubs of the native module, and :mod:`sarbox.typing`
names the shapes of the results (:class:`~sarbox.typing.CopMetrics`,
:class:`~sarbox.typing.RunRecord`, ...) and the end reasons: a 3D mission ends
``"all_reported"`` or ``"time_limit"``, a 2D episode ``"all_found"`` or ``"epoch_limit"``.
"""

from __future__ import annotations

import importlib
import json
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union, cast, overload

import numpy as np
import numpy.typing as npt

from . import _sarbox
from ._sarbox import MissionError, Observation, World, WorldError
from .typing import (
    ALL_FOUND,
    ALL_REPORTED,
    END_REASONS_2D,
    END_REASONS_3D,
    EPOCH_LIMIT,
    TIME_LIMIT,
    ComparisonTable,
    CopMetrics,
    CopReport,
    EndReason,
    EndReason2d,
    EndReason3d,
    EpochArrays,
    PairedRow,
    Planner,
    PlannerLike,
    OtherPlan,
    PlanningSummary,
    RunRecord,
    SeparationBreach,
    WorldLike,
    end_reason_3d,
)

__version__: str = _sarbox.VERSION

__all__ = [
    "World",
    "WorldError",
    "MissionError",
    "Observation",
    "MissionReport",
    "TeamReport",
    "Comparison",
    "run_mission",
    "compare",
    "planner_names",
    "TRAJECTORY_COLUMNS",
    "EndReason",
    "EndReason3d",
    "EndReason2d",
    "ALL_REPORTED",
    "TIME_LIMIT",
    "ALL_FOUND",
    "EPOCH_LIMIT",
    "END_REASONS_3D",
    "END_REASONS_2D",
    "CopMetrics",
    "RunRecord",
    "OtherPlan",
    "SeparationBreach",
    "Planner",
    "PlannerLike",
    "WorldLike",
]

#: Columns of :attr:`MissionReport.trajectory`.
TRAJECTORY_COLUMNS: Tuple[str, ...] = ("t_s", "x_m", "y_m", "z_m", "yaw_rad")


def planner_names() -> List[str]:
    """Names of the built-in planners (``shrinking``, ``mcts``, ``lawnmower``, ``greedy``)."""
    return list(_sarbox.planner_names())


def _pandas() -> Any:
    # Imported by name: pandas is optional and untyped here, and only to_pandas() needs it.
    try:
        return importlib.import_module("pandas")
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_pandas() needs pandas: pip install pandas") from e


class MissionReport:
    """One flown mission: what ``sarbox run`` writes to ``report.json``, with numpy arrays.

    Attributes: ``cop`` (the COP metrics, the same dict as the run folder's ``cop.json``:
    completeness, accuracy, latency_mean_s, found, ...; see :class:`~sarbox.typing.CopMetrics`),
    ``trajectory`` (an (n, 5) float64 array of t, x, y, z, yaw), ``epochs`` (a dict of numpy
    arrays, one entry per decision epoch; see :class:`~sarbox.typing.EpochArrays`), ``end``
    (``"all_reported"`` or ``"time_limit"``), ``reports``, ``violations``, ``summary``
    (``summary.txt``) and ``data`` (the whole report as a dict, as ``report.json`` has it).
    """

    def __init__(self, data: Dict[str, Any], summary: str, fallbacks: Sequence[Optional[str]]):
        #: The whole report as ``report.json`` has it.
        self.data: Dict[str, Any] = data
        #: ``summary.txt``: the run's summary and its COP.
        self.summary: str = summary
        #: The COP metrics (``cop.json``).
        self.cop: CopMetrics = data["cop"]
        traj = data["trajectory"]
        #: (n, 5) float64 array of t, x, y, z, yaw (:data:`TRAJECTORY_COLUMNS`).
        self.trajectory: npt.NDArray[np.float64] = np.array(
            [[s["t_s"], *s["position"], s["yaw_rad"]] for s in traj], dtype=np.float64
        ).reshape(len(traj), 5)
        ep = data["epochs"]
        #: One numpy array per field, one entry per decision epoch.
        self.epochs: EpochArrays = {
            "t_s": np.array([e["t_s"] for e in ep], dtype=np.float64),
            "x_m": np.array([e["position"][0] for e in ep], dtype=np.float64),
            "y_m": np.array([e["position"][1] for e in ep], dtype=np.float64),
            "z_m": np.array([e["position"][2] for e in ep], dtype=np.float64),
            "steps": np.array([len(e["cells"]) for e in ep], dtype=np.int64),
            "iterations": np.array([e["stats"]["iterations"] for e in ep], dtype=np.int64),
            "tree_nodes": np.array([e["stats"]["tree_nodes"] for e in ep], dtype=np.int64),
            "max_depth": np.array([e["stats"]["max_depth"] for e in ep], dtype=np.int64),
            "planner_time_s": np.array([e["stats"]["time_s"] for e in ep], dtype=np.float64),
            "charge_s": np.array([e.get("charge_s", 0.0) for e in ep], dtype=np.float64),
            "while_flying": np.array([e.get("while_flying", False) for e in ep], dtype=np.bool_),
            "fallback": np.array(list(fallbacks), dtype=object),
        }
        #: The cells of each epoch's plan, as lists of (i, j).
        self.epoch_cells: List[List[Tuple[int, int]]] = [[(c["i"], c["j"]) for c in e["cells"]] for e in ep]

    @property
    def world(self) -> str:
        """World name."""
        return cast(str, self.data["world"])

    @property
    def planner(self) -> str:
        """Planner name."""
        return cast(str, self.data["planner"])

    @property
    def seed(self) -> int:
        """Master seed."""
        return cast(int, self.data["seed"])

    @property
    def end(self) -> EndReason3d:
        """Why the mission ended: ``"all_reported"`` (every target it looks for reported) or
        ``"time_limit"`` (:data:`END_REASONS_3D`). ``data["end"]`` keeps ``report.json``'s tag."""
        return end_reason_3d(self.data["end"])

    @property
    def duration_s(self) -> float:
        """Mission time at the end, seconds."""
        return cast(float, self.data["duration_s"])

    @property
    def distance_m(self) -> float:
        """Distance flown, metres."""
        return cast(float, self.data["distance_m"])

    @property
    def expected_targets(self) -> int:
        """Targets looked for."""
        return cast(int, self.data["expected_targets"])

    @property
    def reports(self) -> List[CopReport]:
        """COP reports in time order (a repeated ``track`` is a correction)."""
        return cast(List[CopReport], self.data["reports"])

    @property
    def violations(self) -> List[Dict[str, Any]]:
        """Referee violations (empty in a correct run): ``t_s``, ``position``, ``kind``."""
        return cast(List[Dict[str, Any]], self.data["violations"])

    @property
    def planning(self) -> PlanningSummary:
        """The planning-cost clock and its charge."""
        return cast(PlanningSummary, self.data["planning"])

    @property
    def fallback_epochs(self) -> int:
        """Epochs in which the planner's plan was not flown (the fallback planned instead)."""
        return int(sum(f is not None for f in self.epochs["fallback"]))

    def to_pandas(self, which: str = "epochs") -> Any:
        """A pandas DataFrame of ``epochs`` (default), ``trajectory`` or ``reports``."""
        pd = _pandas()
        if which == "epochs":
            return pd.DataFrame(self.epochs)
        if which == "trajectory":
            return pd.DataFrame(self.trajectory, columns=list(TRAJECTORY_COLUMNS))
        if which == "reports":
            return pd.DataFrame(self.reports)
        raise ValueError(f"which must be 'epochs', 'trajectory' or 'reports', not {which!r}")

    def __repr__(self) -> str:
        c = self.cop
        return (
            f"MissionReport(world={self.world!r}, planner={self.planner!r}, seed={self.seed}, "
            f"end={self.end}, duration_s={self.duration_s:.1f}, completeness={c.get('completeness')}, "
            f"accuracy={c.get('accuracy')}, epochs={len(self.epoch_cells)})"
        )


class TeamReport:
    """One flown team mission: what ``sarbox run WORLD --drones K`` writes to ``team.json``.

    Attributes: ``cop`` (the team's COP: every drone's reports into the one world model),
    ``members`` (one :class:`MissionReport` per drone: its trajectory, epochs, distance,
    violations against the world), ``separation_breaches``, ``distance_per_drone_m``,
    ``planning_s_per_drone`` (each drone's planner time, a measurement), ``summary`` and
    ``data`` (the whole report as ``team.json`` has it).
    """

    def __init__(self, data: Dict[str, Any], summary: str, fallbacks: Sequence[Sequence[Optional[str]]], planning_s: Sequence[float]):
        #: The whole report as ``team.json`` has it.
        self.data: Dict[str, Any] = data
        #: The team's summary (``summary.txt`` of a team run).
        self.summary: str = summary
        #: The team's COP metrics.
        self.cop: CopMetrics = data["cop"]
        #: Each drone's own report, drone 0 first.
        self.members: List[MissionReport] = [MissionReport(m, "", f) for m, f in zip(data["members"], fallbacks)]
        #: Each drone's planner time, seconds (a measurement, not part of a result).
        self.planning_s_per_drone: List[float] = [float(x) for x in planning_s]

    @property
    def world(self) -> str:
        """World name."""
        return cast(str, self.data["world"])

    @property
    def planner(self) -> str:
        """The team planner's name (a Python planner's own name)."""
        return cast(str, self.data["planner"])

    @property
    def seed(self) -> int:
        """Master seed (drone 0's; drone k flies its child seed k)."""
        return cast(int, self.data["seed"])

    @property
    def drones(self) -> int:
        """Drones flown."""
        return cast(int, self.data["drones"])

    @property
    def end(self) -> EndReason3d:
        """Why the mission ended: ``"all_reported"`` or ``"time_limit"``."""
        return end_reason_3d(self.data["end"])

    @property
    def duration_s(self) -> float:
        """Mission time at the end, seconds."""
        return cast(float, self.data["duration_s"])

    @property
    def distance_per_drone_m(self) -> List[float]:
        """Distance each drone flew, metres."""
        return [m.distance_m for m in self.members]

    @property
    def separation_m(self) -> float:
        """The separation refereed between every pair, metres."""
        return cast(float, self.data["separation_m"])

    @property
    def separation_breaches(self) -> List[SeparationBreach]:
        """Stretches in which two drones were closer than the separation (a violation each)."""
        return cast(List[SeparationBreach], self.data["separation_breaches"])

    @property
    def duplicated_coverage(self) -> float:
        """Share of the cells seen by any drone that more than one drone saw."""
        return cast(float, self.data["duplicated_coverage"])

    @property
    def violations(self) -> int:
        """Violations in all: every drone's against the world, and the separation breaches."""
        return sum(len(m.violations) for m in self.members) + len(self.separation_breaches)

    def __repr__(self) -> str:
        c = self.cop
        return (
            f"TeamReport(world={self.world!r}, planner={self.planner!r}, drones={self.drones}, seed={self.seed}, "
            f"end={self.end}, duration_s={self.duration_s:.1f}, completeness={c.get('completeness')}, "
            f"separation_breaches={len(self.separation_breaches)})"
        )


@overload
def run_mission(world: WorldLike, planner: PlannerLike = None, seed: int = 0, *, drones: None = None, **options: Any) -> MissionReport: ...
@overload
def run_mission(world: WorldLike, planner: PlannerLike = None, seed: int = 0, *, drones: int, **options: Any) -> TeamReport: ...
def run_mission(world: WorldLike, planner: PlannerLike = None, seed: int = 0, *, drones: Optional[int] = None, **options: Any) -> Union[MissionReport, TeamReport]:
    """Flies one mission of ``world`` and returns its :class:`MissionReport` (or, with
    ``drones=K``, its :class:`TeamReport`).

    ``world``: a :class:`World`, a bundled name or a path. ``planner``: None (the world's own
    planner, Shrinking POMCP in every bundled world), a built-in name (``shrinking``, ``mcts``,
    ``lawnmower``, ``greedy``) or a Python object with ``plan(observation)`` (flown as it is;
    its state persists across calls). With the default options the mission is exactly the one
    ``sarbox run WORLD --seed SEED`` flies. Options: ``time_limit_s``, ``iterations``,
    ``planning_cost`` (``"free"``, ``"measured:1"``, ``"flat:0.5"``, ... as ``--planning-cost``),
    ``plan_while_flying``, ``plan_ahead_start`` (``"just-in-time"`` or ``"leg-start"``),
    ``trajectory_every_s``, ``belief_snapshots``.

    ``drones=K`` (1 to 8) flies a team as ``sarbox run WORLD --drones K`` does: ``planner`` is
    then None (``coordinated``), a team planner's name (``coordinated``, ``independent``,
    ``strips``, ``greedy``) or one Python planner object that plans for every drone: its
    observation also has ``drone`` (which one, from 0), ``drones`` and ``others`` (every other
    drone's last plan, :class:`~sarbox.typing.OtherPlan`). A team of one flies the single
    mission exactly.
    """
    if drones is not None:
        text, summary, fallbacks, planning = _sarbox.run_team_json(world, int(drones), planner, int(seed), **options)
        return TeamReport(json.loads(text), summary, fallbacks, planning)
    text, summary, fallbacks1 = _sarbox.run_mission_json(world, planner, int(seed), **options)
    return MissionReport(json.loads(text), summary, fallbacks1)


class Comparison:
    """The paired 3D comparison, as ``sarbox compare --sim 3d`` writes it.

    ``records``: one :class:`~sarbox.typing.RunRecord` per run (``records.jsonl``, as the CLI
    writes it); ``markdown``: the tables (``summary.md``); ``table``: the comparison table
    (:class:`~sarbox.typing.ComparisonTable`: rows of summaries, paired rows); ``paired``: the
    paired rows (planner - baseline on the same world and seed); ``summary_csv`` /
    ``paired_csv``: the CSV files.
    """

    def __init__(self, records: List[RunRecord], markdown: str, table: ComparisonTable, summary_csv: str, paired_csv: str):
        #: One record per run, as ``records.jsonl`` has it.
        self.records: List[RunRecord] = records
        #: ``summary.md``: the tables.
        self.markdown: str = markdown
        for row in table.get("paired", []):
            # JSON has no tuples: make each (metric name, differences) pair the tuple it is typed as.
            row["metrics"] = [(name, stats) for name, stats in row["metrics"]]
        #: The comparison table.
        self.table: ComparisonTable = table
        #: The paired rows: each arm minus the baseline on the same worlds and seeds.
        self.paired: List[PairedRow] = table.get("paired", [])
        #: ``summary.csv``.
        self.summary_csv: str = summary_csv
        #: ``paired.csv``.
        self.paired_csv: str = paired_csv

    def paired_row(self, arm: str, group: Optional[str] = None) -> Optional[PairedRow]:
        """The paired row of ``arm`` (vs the baseline) in ``group`` (default: the first group)."""
        group = group if group is not None else self.table["groups"][0]
        return next((r for r in self.paired if r["arm"] == arm and r["group"] == group), None)

    def to_pandas(self) -> Any:
        """The records as a pandas DataFrame (one row per run)."""
        return _pandas().DataFrame(self.records)

    def __repr__(self) -> str:
        arms = sorted({r["arm"] for r in self.records})
        return f"Comparison({len(self.records)} runs, arms={arms})"


def compare(
    worlds: Iterable[WorldLike],
    planners: Iterable[PlannerLike],
    seeds: int,
    jobs: Optional[int] = None,
    baseline: str = "lawnmower",
    seed_base: int = 0,
    iterations: Optional[int] = None,
    planning_cost: Optional[str] = None,
) -> Comparison:
    """Runs the paired 3D comparison (``sarbox compare --sim 3d``) and returns its :class:`Comparison`.

    ``worlds``: Worlds, bundled names or paths. ``planners``: built-in names and Python planner
    objects (named by their ``name`` attribute, else their class name); the table lists the
    built-in planners first, then the Python ones, all paired on the same worlds and seeds
    ``seed_base .. seed_base + seeds``. Each mission flies its own ``copy.deepcopy`` of a Python
    planner. ``jobs``: threads (default: all cores); the GIL is released while the Rust jobs
    run and each Python planner call takes it.
    """
    lines, markdown, table, summary_csv, paired_csv = _sarbox.compare_json(
        list(worlds), list(planners), int(seeds), jobs, baseline, int(seed_base), iterations, planning_cost
    )
    records: List[RunRecord] = [json.loads(line) for line in lines.splitlines() if line]
    return Comparison(records, markdown, json.loads(table), summary_csv, paired_csv)
