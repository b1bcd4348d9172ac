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
"""

from __future__ import annotations

import json
from typing import Any, Iterable, Optional, Sequence

import numpy as np

from . import _sarbox
from ._sarbox import MissionError, Observation, World, WorldError

__version__ = _sarbox.VERSION

__all__ = [
    "World",
    "WorldError",
    "MissionError",
    "Observation",
    "MissionReport",
    "Comparison",
    "run_mission",
    "compare",
    "planner_names",
]

#: Columns of :attr:`MissionReport.trajectory`.
TRAJECTORY_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "yaw_rad")


def planner_names() -> list:
    """Names of the built-in planners (``shrinking``, ``mcts``, ``lawnmower``, ``greedy``)."""
    return list(_sarbox.planner_names())


def _pandas():
    try:
        import pandas  # noqa: F401
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_pandas() needs pandas: pip install pandas") from e
    return pandas


class MissionReport:
    """One flown mission: what ``sarbox run`` writes to ``report.json``, with numpy arrays.

    Attributes: ``cop`` (the COP metrics, the same dict as the run folder's ``cop.json``:
    completeness, accuracy, latency_mean_s, found, ...), ``trajectory`` (an (n, 5) float64
    array of t, x, y, z, yaw), ``epochs`` (a dict of numpy arrays, one entry per decision
    epoch), ``reports``, ``violations``, ``summary`` (``summary.txt``) and ``data`` (the whole
    report as a dict).
    """

    def __init__(self, data: dict, summary: str, fallbacks: Sequence[Optional[str]]):
        self.data = data
        self.summary = summary
        self.cop: dict = data["cop"]
        traj = data["trajectory"]
        self.trajectory = np.array(
            [[s["t_s"], *s["position"], s["yaw_rad"]] for s in traj], dtype=np.float64
        ).reshape(len(traj), 5)
        ep = data["epochs"]
        self.epochs = {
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
            "while_flying": np.array([e.get("while_flying", False) for e in ep], dtype=bool),
            "fallback": np.array(list(fallbacks), dtype=object),
        }
        #: The cells of each epoch's plan, as lists of (i, j).
        self.epoch_cells = [[(c["i"], c["j"]) for c in e["cells"]] for e in ep]

    world = property(lambda self: self.data["world"], doc="World name.")
    planner = property(lambda self: self.data["planner"], doc="Planner name.")
    seed = property(lambda self: self.data["seed"], doc="Master seed.")
    end = property(lambda self: self.data["end"], doc="Why it ended: AllReported or TimeLimit.")
    duration_s = property(lambda self: self.data["duration_s"], doc="Mission time at the end, seconds.")
    distance_m = property(lambda self: self.data["distance_m"], doc="Distance flown, metres.")
    expected_targets = property(lambda self: self.data["expected_targets"], doc="Targets looked for.")
    reports = property(lambda self: self.data["reports"], doc="COP reports in time order.")
    violations = property(lambda self: self.data["violations"], doc="Referee violations (empty in a correct run).")
    planning = property(lambda self: self.data["planning"], doc="The planning-cost clock and its charge.")

    @property
    def fallback_epochs(self) -> int:
        """Epochs in which the planner's plan was not flown (the fallback planned instead)."""
        return int(sum(f is not None for f in self.epochs["fallback"]))

    def to_pandas(self, which: str = "epochs"):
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


def run_mission(world: Any, planner: Any = None, seed: int = 0, **options: Any) -> MissionReport:
    """Flies one mission of ``world`` and returns its :class:`MissionReport`.

    ``world``: a :class:`World`, a bundled name or a path. ``planner``: None (the world's own
    planner, Shrinking POMCP in every bundled world), a built-in name (``shrinking``, ``mcts``,
    ``lawnmower``, ``greedy``) or a Python object with ``plan(observation)`` (flown as it is;
    its state persists across calls). With the default options the mission is exactly the one
    ``sarbox run WORLD --seed SEED`` flies. Options: ``time_limit_s``, ``iterations``,
    ``planning_cost`` (``"free"``, ``"measured:1"``, ``"flat:0.5"``, ... as ``--planning-cost``),
    ``plan_while_flying``, ``trajectory_every_s``, ``belief_snapshots``.
    """
    text, summary, fallbacks = _sarbox.run_mission_json(world, planner, int(seed), **options)
    return MissionReport(json.loads(text), summary, fallbacks)


class Comparison:
    """The paired 3D comparison, as ``sarbox compare --sim 3d`` writes it.

    ``records``: one dict per run (``records.jsonl``); ``markdown``: the tables
    (``summary.md``); ``table``: the comparison table (rows of summaries, paired rows);
    ``paired``: the paired rows (planner - baseline on the same world and seed);
    ``summary_csv`` / ``paired_csv``: the CSV files.
    """

    def __init__(self, records: list, markdown: str, table: dict, summary_csv: str, paired_csv: str):
        self.records = records
        self.markdown = markdown
        self.table = table
        self.paired = table.get("paired", [])
        self.summary_csv = summary_csv
        self.paired_csv = paired_csv

    def paired_row(self, arm: str, group: Optional[str] = None) -> Optional[dict]:
        """The paired row of ``arm`` (vs the baseline) in ``group`` (default: the first group)."""
        group = group if group is not None else self.table["groups"][0]
        return next((r for r in self.paired if r["arm"] == arm and r["group"] == group), None)

    def to_pandas(self):
        """The records as a pandas DataFrame (one row per run)."""
        return _pandas().DataFrame(self.records)

    def __repr__(self) -> str:
        arms = sorted({r["arm"] for r in self.records})
        return f"Comparison({len(self.records)} runs, arms={arms})"


def compare(
    worlds: Iterable[Any],
    planners: Iterable[Any],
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
    records = [json.loads(line) for line in lines.splitlines() if line]
    return Comparison(records, markdown, json.loads(table), summary_csv, paired_csv)
