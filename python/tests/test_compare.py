"""The paired comparison from Python: the CLI's records, and Python planners next to the built-in ones."""

import json
import subprocess

import pytest

import sarbox
from test_mission import Hopper


def strip(rec):
    return {k: v for k, v in rec.items() if k != "planner_time_s"}


def test_records_equal_the_cli(sarbox_bin, tmp_path):
    out = tmp_path / "cmp"
    subprocess.run(
        [sarbox_bin, "compare", "--sim", "3d", "--worlds", "small", "--planners", "greedy,lawnmower",
         "--seeds", "3", "--jobs", "2", "--out", str(out), "--no-figures"],
        check=True,
        capture_output=True,
    )
    cli = [json.loads(line) for line in (out / "records.jsonl").read_text().splitlines()]
    c = sarbox.compare(["small"], ["greedy", "lawnmower"], seeds=3, jobs=2)
    # The CLI keeps the success curves for its figure; the rest of every record is equal.
    drop = lambda r: {k: v for k, v in strip(r).items() if k != "curves"}
    assert [drop(r) for r in c.records] == [drop(r) for r in cli]
    cli_paired = (out / "paired.csv").read_text().splitlines()
    assert c.paired_csv.splitlines()[0] == cli_paired[0]


def test_python_planner_enters_the_comparison(small):
    c = sarbox.compare([small], ["lawnmower", Hopper()], seeds=3, jobs=2)
    arms = [r["arm"] for r in c.records]
    assert arms == ["lawnmower"] * 3 + ["hopper"] * 3
    assert [r["seed"] for r in c.records] == [0, 1, 2, 0, 1, 2]
    row = c.paired_row("hopper")
    assert row is not None and row["baseline"] == "lawnmower" and row["pairs"] == 3
    assert "hopper" in c.markdown.lower() and "lawnmower" in c.markdown.lower()
    # Paired on the same seeds: each job is the mission run_mission flies with that seed.
    for rec in c.records[3:]:
        r = sarbox.run_mission(small, planner=Hopper(), seed=rec["seed"])
        assert rec["completeness"] == r.cop["completeness"]
        assert rec["distance_m"] == r.distance_m
        assert rec["fallback_epochs"] == 0


def test_thread_count_does_not_change_results(small):
    a = sarbox.compare([small], ["greedy", Hopper()], seeds=2, jobs=1)
    b = sarbox.compare([small], ["greedy", Hopper()], seeds=2, jobs=2)
    assert [strip(r) for r in a.records] == [strip(r) for r in b.records]


def test_raising_planner_in_compare_does_not_crash(small):
    class Broken:
        name = "broken"

        def plan(self, obs):
            raise RuntimeError("no plan today")

    c = sarbox.compare([small], ["lawnmower", Broken()], seeds=2, jobs=2)
    broken = [r for r in c.records if r["arm"] == "broken"]
    assert len(broken) == 2 and all(r["fallback_epochs"] == r["epochs"] > 0 for r in broken)


def test_compare_errors(small):
    with pytest.raises(ValueError, match="unknown planner"):
        sarbox.compare([small], ["lawnmower", "dijkstra"], seeds=1)
    with pytest.raises(sarbox.MissionError, match="built-in planner"):

        class Greedy:
            name = "greedy"

            def plan(self, obs):
                return []

        sarbox.compare([small], ["lawnmower", Greedy()], seeds=1)
    with pytest.raises(sarbox.MissionError, match="seeds"):
        sarbox.compare([small], ["lawnmower"], seeds=0)
