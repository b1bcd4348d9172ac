"""Typing: the installed package ships `py.typed` and the native module's stubs, the stubs
match the native module (`mypy.stubtest`), `mypy --strict` accepts the package and a typed
use of it, and that typed use runs."""

import pathlib
import subprocess
import sys

import pytest

import sarbox

HERE = pathlib.Path(__file__).resolve().parent
USAGE = HERE / "typed" / "usage.py"

# mypy (pinned in the `test` extra and in .ci/run) needs Python >= 3.10; the package supports 3.9.
needs_mypy = pytest.mark.skipif(sys.version_info < (3, 10), reason="mypy needs Python >= 3.10")


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """An empty folder with one mypy cache for every check here (numpy and gymnasium are
    analysed once), and a config file naming it (stubtest reads the cache folder from there)."""
    d = tmp_path_factory.mktemp("mypy")
    (d / "mypy.ini").write_text(f"[mypy]\ncache_dir = {d / '.mypy_cache'}\n")
    return d


def mypy(*args, cwd, module="mypy", expect=0):
    """Runs mypy (or `mypy.stubtest`) with this interpreter, so it sees the installed sarbox;
    from an empty folder, so `sarbox` is the installed package and not python/sarbox."""
    out = subprocess.run(
        [sys.executable, "-m", module, *args, "--mypy-config-file" if module != "mypy" else "--config-file", str(cwd / "mypy.ini")],
        cwd=cwd,
        capture_output=True,
        text=True,
    )
    assert out.returncode == expect, out.stdout + out.stderr
    return out.stdout


def test_package_ships_py_typed_and_stubs():
    root = pathlib.Path(sarbox.__file__).resolve().parent
    assert (root / "py.typed").is_file()
    assert (root / "_sarbox.pyi").is_file()


@needs_mypy
def test_mypy_strict_accepts_the_package_and_a_typed_use(work):
    mypy("--strict", "--no-color-output", "-p", "sarbox", cwd=work)
    mypy("--strict", "--no-color-output", str(USAGE), cwd=work)


@needs_mypy
def test_mypy_catches_misuse(work):
    """The types have teeth: a misspelt COP key, the Rust end tag and a wrong argument type fail."""
    bad = work / "bad.py"
    bad.write_text(
        "import sarbox\n"
        "r = sarbox.run_mission('small', seed=1)\n"
        "x = r.cop['completenes']\n"
        "if r.end == 'AllReported':\n"
        "    pass\n"
        "sarbox.World.bundled(3)\n"
    )
    out = mypy("--strict", "--no-color-output", str(bad), cwd=work, expect=1)
    assert '"CopMetrics" has no key "completenes"' in out, out
    assert "Non-overlapping equality check" in out, out
    assert 'incompatible type "int"; expected "str"' in out, out


@needs_mypy
def test_stubs_match_the_native_module(work):
    mypy("sarbox._sarbox", cwd=work, module="mypy.stubtest")


def test_typed_use_runs():
    sys.path.insert(0, str(USAGE.parent))
    try:
        import usage
    finally:
        sys.path.remove(str(USAGE.parent))
    end, completeness, found = usage.mission()
    assert end in ("all_reported", "time_limit") and found >= 0
    assert completeness is None or 0.0 <= completeness <= 1.0
    assert len(usage.comparison()) == 2
    assert usage.episode() in ("all_found", "epoch_limit")
    drones, team_completeness, _ = usage.team()
    assert drones == 2 and (team_completeness is None or 0.0 <= team_completeness <= 1.0)


def test_end_reasons_are_the_documented_strings():
    assert sarbox.END_REASONS_3D == ("all_reported", "time_limit")
    assert sarbox.END_REASONS_2D == ("all_found", "epoch_limit")
    assert (sarbox.ALL_REPORTED, sarbox.TIME_LIMIT, sarbox.ALL_FOUND, sarbox.EPOCH_LIMIT) == sarbox.END_REASONS_3D + sarbox.END_REASONS_2D
    assert sarbox.typing.end_reason_3d("AllReported") == "all_reported"
    assert sarbox.typing.end_reason_3d("TimeLimit") == "time_limit"
    with pytest.raises(ValueError, match="unknown mission end"):
        sarbox.typing.end_reason_3d("Crashed")
