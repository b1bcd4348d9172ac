"""`sarbox companion` (the planner in the loop) against `sarbox vehicle` on localhost UDP.

The companion's search is compared with the in-process `sarbox run` of the same world, planner
and seed. Over the link, timing is not deterministic: the vehicle runs at --speed times the wall
clock, so the planner's own time and the position messages' spacing become hover time and
arrival delays in simulated seconds. Measured with bench/mavlink/companion.py (debug build, 2
cores under a load average of 7-9): at --speed 20 / --position-hz 50 over 8 repeats of
neighborhood, Shrinking, seed 3, completeness -0.25..0 and mean latency +3.5..+43 s from the
in-process run (1.0, 122.75 s). The tolerances below are those with margin.
"""

import json
import subprocess
import time

import pytest

from test_mavlink import cli, free_udp_port

pytest.importorskip("pymavlink.mavutil")

COMPLETENESS_TOL = 0.5
LATENCY_TOL_S = (-30.0, 90.0)


def report(run_dir):
    return json.loads((run_dir / "report.json").read_text())


def test_companion_flies_neighborhood_end_to_end_near_the_in_process_cop(tmp_path):
    seed, planner = 3, "shrinking"
    ref_dir = tmp_path / "in-process"
    subprocess.run([cli(), "run", "neighborhood", "--planner", planner, "--seed", str(seed), "--out", str(ref_dir),
                    "--no-figures"], check=True, capture_output=True, timeout=120)
    ref = report(ref_dir)
    port = free_udp_port()
    veh = subprocess.Popen([cli(), "vehicle", "neighborhood", "--mavlink", f"udpout:127.0.0.1:{port}", "--speed", "20",
                            "--position-hz", "50"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out = tmp_path / "companion"
    try:
        done = subprocess.run([cli(), "companion", "neighborhood", "--mavlink", f"udpin:127.0.0.1:{port}", "--planner",
                               planner, "--seed", str(seed), "--out", str(out)],
                              capture_output=True, text=True, timeout=80)
    finally:
        veh.kill()
        veh.communicate()
    assert done.returncode == 0, done.stderr
    assert "completeness" in done.stdout and "sent home (RTL)" in done.stdout
    got = report(out)
    assert got["end"] in ("AllReported", "TimeLimit")
    # The companion knows the mission time only from the vehicle's position messages, so it sees
    # the 300 s limit at the first message at or after it: at most one message interval late
    # (speed 20 x 1/50 s = 0.4 simulated seconds). A CI run ended at 300.1 s.
    assert got["duration_s"] <= 300.0 + 20 / 50 + 1e-6
    assert len(got["reports"]) > 0
    assert got["violations"] == []
    assert len(got["epochs"]) > 3
    # Same report shape as `sarbox run`.
    assert set(got) == set(ref)
    for f in ("summary.txt", "cop.json", "trajectory.csv", "epochs.csv", "config.ron"):
        assert (out / f).is_file(), f
    c, c_ref = got["cop"]["completeness"] or 0.0, ref["cop"]["completeness"] or 0.0
    assert abs(c - c_ref) <= COMPLETENESS_TOL, (c, c_ref)
    lat, lat_ref = got["cop"]["latency_mean_s"], ref["cop"]["latency_mean_s"]
    assert LATENCY_TOL_S[0] <= lat - lat_ref <= LATENCY_TOL_S[1], (lat, lat_ref)


def test_companion_without_a_vehicle_says_so_within_its_wait():
    port = free_udp_port()
    t0 = time.monotonic()
    done = subprocess.run([cli(), "companion", "neighborhood", "--mavlink", f"udpin:127.0.0.1:{port}", "--wait", "1"],
                          capture_output=True, text=True, timeout=30)
    assert done.returncode == 1
    assert "no vehicle heartbeat" in done.stderr
    assert time.monotonic() - t0 < 15


def test_companion_reports_a_link_that_dies_mid_mission():
    port = free_udp_port()
    veh = subprocess.Popen([cli(), "vehicle", "neighborhood", "--mavlink", f"udpout:127.0.0.1:{port}", "--speed", "5"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    comp = subprocess.Popen([cli(), "companion", "neighborhood", "--mavlink", f"udpin:127.0.0.1:{port}",
                             "--link-timeout", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(4)
        veh.kill()
        veh.communicate()
        _, err = comp.communicate(timeout=20)
    finally:
        comp.kill()
    assert comp.returncode == 1
    assert "link to the vehicle is dead" in err
