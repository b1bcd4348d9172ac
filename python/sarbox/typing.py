"""Types of sarbox's Python API: what it accepts (worlds, planners), why missions end, and
the shapes of the dicts it hands back.

Results cross from Rust as JSON of the Rust types, so each dict below has exactly the fields
of the file the CLI writes (``cop.json``, ``report.json``, ``records.jsonl``, ...). The
``TypedDict`` classes name and type those fields for type checkers and editors; at run time
they are plain ``dict`` (``report.cop["completeness"]`` is a dict lookup). ``None`` means
undefined (no targets, no reports, ...), never a stand-in 0 or 1.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Final, List, Literal, Optional, Protocol, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

from ._sarbox import Observation, World

__all__ = [
    "WorldLike",
    "Planner",
    "PlannerLike",
    "EndReason3d",
    "EndReason2d",
    "EndReason",
    "END_REASONS_3D",
    "END_REASONS_2D",
    "ALL_REPORTED",
    "TIME_LIMIT",
    "ALL_FOUND",
    "EPOCH_LIMIT",
    "end_reason_3d",
    "TargetOutcome",
    "CopMetrics",
    "CopReport",
    "PlanningSummary",
    "EpochArrays",
    "RunRecord",
    "PairedStats",
    "PairedRow",
    "ComparisonTable",
    "StepInfo",
    "HeightParams",
    "WorldIssue",
    "OtherPlan",
    "SeparationBreach",
]

# --- Arguments -----------------------------------------------------------------------------

#: A world argument: a :class:`sarbox.World`, a bundled name (``small``, ...) or a path to a
#: RON world file (an existing file wins over a bundled name).
WorldLike = Union[World, str, "os.PathLike[str]"]


class Planner(Protocol):
    """A Python planner: ``plan`` gets the decision epoch's :class:`sarbox.Observation` and
    returns the cells to fly to, in order, as (i, j). An optional ``name`` attribute names it
    in tables (else its class name)."""

    def plan(self, obs: Observation) -> Sequence[Tuple[int, int]]:
        """The cells to fly to next, in order."""
        ...


#: A planner argument: None (the world's own planner), a built-in name (``shrinking``,
#: ``mcts``, ``lawnmower``, ``greedy``) or a :class:`Planner` object.
PlannerLike = Union[None, str, Planner]

# --- End reasons ---------------------------------------------------------------------------

#: Why a 3D mission (``MissionReport.end``, ``sarbox/Search-v0``'s ``info["end"]``) ended:
#: every target the mission looks for was reported, or the mission time limit passed.
EndReason3d = Literal["all_reported", "time_limit"]
#: Why a 2D episode (``sarbox/Search2D-v0``'s ``info["end"]``) ended: every hidden target was
#: found, or the decision-epoch limit was reached.
EndReason2d = Literal["all_found", "epoch_limit"]
#: Any end reason.
EndReason = Union[EndReason3d, EndReason2d]

#: 3D: as many targets reported as the mission looks for (the episode is ``terminated``).
ALL_REPORTED: Final = "all_reported"
#: 3D: the mission time limit passed first (the episode is ``truncated``).
TIME_LIMIT: Final = "time_limit"
#: 2D: every hidden target was found (``terminated``).
ALL_FOUND: Final = "all_found"
#: 2D: the decision-epoch limit was reached first (``truncated``).
EPOCH_LIMIT: Final = "epoch_limit"

#: Every 3D end reason.
END_REASONS_3D: Tuple[EndReason3d, ...] = (ALL_REPORTED, TIME_LIMIT)
#: Every 2D end reason.
END_REASONS_2D: Tuple[EndReason2d, ...] = (ALL_FOUND, EPOCH_LIMIT)

#: The Rust ``EndReason`` tag in ``report.json`` / ``records.jsonl`` -> the documented string.
_END_OF_TAG: Dict[str, EndReason3d] = {"AllReported": ALL_REPORTED, "TimeLimit": TIME_LIMIT}


def end_reason_3d(tag: str) -> EndReason3d:
    """The documented end reason of a 3D mission from the tag ``report.json`` writes
    (``AllReported`` -> ``all_reported``, ``TimeLimit`` -> ``time_limit``)."""
    try:
        return _END_OF_TAG[tag]
    except KeyError:
        raise ValueError(f"unknown mission end {tag!r}; expected one of {sorted(_END_OF_TAG)}") from None


# --- Missions ------------------------------------------------------------------------------


class TargetOutcome(TypedDict):
    """One target's COP outcome (an entry of :attr:`CopMetrics.per_target`)."""

    #: Index of the target among the mission's targets.
    target: int
    #: Index of its vehicle in the world, if known.
    vehicle: Optional[int]
    #: When it came into scope, seconds.
    scope_start_s: float
    #: Exact mission time of its first correct report (None: never within the limit).
    first_correct_s: Optional[float]
    #: Latency in whole seconds, or the never-reported penalty.
    latency_s: float
    #: True when ``latency_s`` is the never-reported penalty.
    penalised: bool


class CopMetrics(TypedDict):
    """The COP metrics of one mission: ``cop.json``, :attr:`sarbox.MissionReport.cop` and the
    3D gym's final ``info["cop"]``. Every metric covers the trial window [0, time_limit_s]."""

    #: Location tolerance of the report-to-target association, metres.
    location_tolerance_m: float
    #: The trial window's end (mission time limit), seconds.
    time_limit_s: float
    #: Targets in scope by the time limit.
    targets: int
    #: Their information elements, 3 per target (class, colour, location).
    elements: int
    #: Correct elements in the final COP.
    elements_correct: int
    #: The headline COP completeness: correct elements / elements, at the time limit.
    completeness: Optional[float]
    #: Time-average of the running completeness.
    completeness_time_mean: Optional[float]
    #: Running completeness sampled each second, t = 0 .. floor(time_limit_s).
    completeness_series: List[Optional[float]]
    #: Reports in the final COP (corrections are not extra reports).
    reports: int
    #: Of those, correct: associated with a target, class and colour right.
    reports_correct: int
    #: Corrections applied.
    corrections: int
    #: COP accuracy: correct reports / reports.
    accuracy: Optional[float]
    #: Mean reporting latency over targets (never-reported ones at the penalty), seconds.
    latency_mean_s: Optional[float]
    #: Mean latency over the correctly reported targets only, seconds.
    latency_mean_found_s: Optional[float]
    #: Targets never correctly reported within the limit.
    never_reported: int
    #: Targets correctly reported at least once within the limit.
    found: int
    #: found / targets.
    found_share: Optional[float]
    #: Mission time by which every target had its first correct report, whole seconds.
    time_to_find_all_s: Optional[float]
    #: Per-target outcomes, in target order.
    per_target: List[TargetOutcome]


#: One COP report as the world model issued it (an entry of :attr:`MissionReport.reports`):
#: ``track`` (id; a later report with the same id corrects the earlier one), ``time_s``
#: (mission time, seconds), ``class`` (``Sedan``, ``Suv``, ``Truck``, ``Van``, ``Pickup``),
#: ``colour`` (``Red``, ``Blue``, ...), ``position`` ([x, y], metres) and ``confidence`` (the
#: track's probability of being a target of interest when reported). The functional form
#: because ``class`` is a Python keyword.
CopReport = TypedDict(
    "CopReport",
    {"track": int, "time_s": float, "class": str, "colour": str, "position": List[float], "confidence": float},
)


class PlanningSummary(TypedDict):
    """The planning-cost clock of a mission and what it cost (:attr:`MissionReport.planning`)."""

    #: The clock: cost model, plan-while-flying, anytime budget (as ``report.json`` writes it).
    clock: Dict[str, Any]
    #: False with a measured clock: the results depend on the machine.
    deterministic: bool
    #: Mission seconds charged for planner calls, in all.
    charged_s: float
    #: Mission seconds the drone hovered waiting for a plan.
    waited_s: float


class EpochArrays(TypedDict):
    """:attr:`MissionReport.epochs`: one numpy array per field, one entry per decision epoch."""

    #: Mission time of the planner call, seconds.
    t_s: npt.NDArray[np.float64]
    #: Drone position at the call, metres.
    x_m: npt.NDArray[np.float64]
    y_m: npt.NDArray[np.float64]
    z_m: npt.NDArray[np.float64]
    #: Cells in the epoch's plan.
    steps: npt.NDArray[np.int64]
    #: Planner search iterations (0 for planners that do not search).
    iterations: npt.NDArray[np.int64]
    #: Search-tree nodes.
    tree_nodes: npt.NDArray[np.int64]
    #: Deepest search-tree level.
    max_depth: npt.NDArray[np.int64]
    #: Planner wall time, seconds (a measurement).
    planner_time_s: npt.NDArray[np.float64]
    #: Mission seconds the planning-cost clock charged for the call.
    charge_s: npt.NDArray[np.float64]
    #: Planned while flying the previous leg.
    while_flying: npt.NDArray[np.bool_]
    #: Why the planner's plan was not flown (None: it was), as ``epochs.csv`` prints it.
    fallback: npt.NDArray[np.object_]


# --- The paired comparison -----------------------------------------------------------------


class _RunRecordBase(TypedDict):
    job: int
    world: str
    planner: Optional[str]
    arm: str
    perception: str
    seed_index: int
    seed: int
    targets: int
    completeness: Optional[float]
    completeness_time_mean: Optional[float]
    accuracy: Optional[float]
    reports: int
    latency_mean_s: Optional[float]
    never_reported: int
    found_share: Optional[float]
    time_to_find_all_s: Optional[float]
    end: Literal["AllReported", "TimeLimit"]
    duration_s: float
    distance_m: float
    epochs: int
    fallback_epochs: int
    unreachable: int
    violations: int
    clearance_breaches: int
    planner_time_s: float
    planning_charged_s: float
    planning_waited_s: float
    deterministic: bool
    fingerprint: int
    curves: Optional[Dict[str, Any]]


class RunRecord(_RunRecordBase, total=False):
    """One run of the paired comparison: a line of ``records.jsonl`` (:attr:`Comparison.records`).

    ``job`` (global index), ``world`` (label), ``planner`` (built-in name, None for a Python
    planner, then named in ``user_planner``), ``arm`` (table label), ``perception``,
    ``seed_index``, ``seed``, the COP metrics of :class:`CopMetrics` of the same names,
    ``end`` (the Rust tag as ``records.jsonl`` writes it, ``AllReported`` / ``TimeLimit``;
    :func:`end_reason_3d` gives the documented string), ``duration_s``, ``distance_m``,
    ``epochs``, ``fallback_epochs``, ``unreachable``, ``violations``, ``clearance_breaches`` (stretches flown inside the safety clearance), ``planner_time_s`` (a
    measurement), ``planning_charged_s``, ``planning_waited_s``, ``deterministic``,
    ``fingerprint`` (the mission's hash: same run, same value) and ``curves`` (None unless
    kept).
    """

    #: The Python planner's name (present only for Python planners).
    user_planner: str


class PairedStats(TypedDict):
    """Paired differences arm - baseline of one metric over the same seeds."""

    #: Pairs used (both values finite).
    n: int
    #: Pairs skipped (a value NaN or infinite, or unmatched).
    skipped: int
    #: Mean difference (None when n = 0).
    mean_diff: Optional[float]
    #: Sample standard deviation of the differences (None when n < 2).
    sd_diff: Optional[float]
    #: Paired 95% CI of the mean difference, ``{"lo": .., "hi": ..}`` (None when undefined).
    ci95: Optional[Dict[str, float]]
    #: Pairs with arm > baseline.
    wins: int
    #: Pairs with arm < baseline.
    losses: int
    #: Pairs with arm == baseline exactly.
    ties: int


class PairedRow(TypedDict):
    """One arm against the baseline in one group (:attr:`Comparison.paired`)."""

    #: Group label (a world; ``all`` pools every group).
    group: str
    #: The arm compared.
    arm: str
    #: The baseline arm.
    baseline: str
    #: Seeds with a run of both.
    pairs: int
    #: ``[metric name, paired differences]`` per paired metric, in table order.
    metrics: List[Tuple[str, PairedStats]]


class ComparisonTable(TypedDict):
    """The comparison table (:attr:`Comparison.table`), as the Rust ``Comparison`` serialises."""

    #: The metrics in column order: name, label, bounds, better, precision, show, measured.
    metrics: List[Dict[str, Any]]
    #: Groups in order (pooled last when there is more than one).
    groups: List[str]
    #: Summaries per (group, arm): group, arm, runs, metrics, success, violations.
    rows: List[Dict[str, Any]]
    #: The baseline of the paired rows (None: no pairing).
    baseline: Optional[str]
    #: Every arm but the baseline against the baseline, per group.
    paired: List[PairedRow]


# --- Gymnasium -----------------------------------------------------------------------------


class _StepInfoBase(TypedDict):
    time_s: float
    epochs: int
    found: int
    reported: int
    targets_remaining: int
    action_mask: npt.NDArray[np.int8]
    cell: Tuple[int, int]


class StepInfo(_StepInfoBase, total=False):
    """The ``info`` dict of ``reset`` and ``step`` in :mod:`sarbox.gym`.

    Always: ``time_s`` (mission time; 2D: distance / nominal speed), ``epochs`` (decisions so
    far), ``found`` (targets found), ``reported`` (3D: tracks reported; 2D: = found),
    ``targets_remaining``, ``action_mask`` (1 where the action moves the drone) and ``cell``
    (the drone's exact cell). ``reset`` adds ``seed``. In 3D: the COP metrics so far
    (``completeness``, ``accuracy``, ``latency_mean_s``, ``found_share``, ``reports``). At the
    end: ``end`` (an :data:`EndReason`) and, in 3D, ``cop`` (the whole :class:`CopMetrics`).
    """

    #: The mission seed of the episode (``reset`` only).
    seed: int
    #: 3D: COP completeness so far.
    completeness: Optional[float]
    #: 3D: COP accuracy so far.
    accuracy: Optional[float]
    #: 3D: mean reporting latency so far, seconds.
    latency_mean_s: Optional[float]
    #: 3D: share of targets found so far.
    found_share: Optional[float]
    #: 3D: reports in the COP so far.
    reports: int
    #: At the end: why the episode ended.
    end: EndReason
    #: 3D, at the end: the mission's COP metrics.
    cop: CopMetrics


# --- Worlds --------------------------------------------------------------------------------


class HeightParams(TypedDict):
    """The height adjustment of a world (:attr:`sarbox.World.height`)."""

    #: Initial search altitude, metres.
    h_init_m: float
    #: Climb step, metres.
    dh_m: float
    #: Highest altitude, metres.
    h_max_m: float
    #: Fewest free lattice points a usable cell needs.
    tau: int
    #: Lattice points per cell side.
    samples_per_side: int


class WorldIssue(TypedDict):
    """One problem of a refused world (an entry of ``sarbox.WorldError.issues``)."""

    #: Field path, e.g. ``vehicles[2].position``.
    field: str
    #: What is wrong.
    message: str
    #: Line in the source (None when unknown).
    line: Optional[int]
    #: Column in the source (None when unknown).
    column: Optional[int]


# --- Teams ---------------------------------------------------------------------------------


class OtherPlan(TypedDict):
    """Another drone's last plan, as a team drone's planner sees it (``Observation.others``)."""

    #: The drone, counted from 0.
    drone: int
    #: Mission time it planned at, seconds.
    time_s: float
    #: Where it was then (x, y, z), metres.
    position: Tuple[float, float, float]
    #: The plan's cells (i, j), in flight order.
    cells: List[Tuple[int, int]]


class SeparationBreach(TypedDict):
    """Two drones closer than the separation over a stretch of steps (``team.json``)."""

    #: The two drones (counted from 0, the lower first).
    drones: Tuple[int, int]
    #: Mission time of the stretch's first step, seconds.
    t_s: float
    #: Mission time of its last step, seconds.
    end_t_s: float
    #: The first drone's position at the closest approach.
    position: Tuple[float, float, float]
    #: The least distance between the two drones' centres, metres.
    closest_m: float
