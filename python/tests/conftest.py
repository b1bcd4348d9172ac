"""Shared fixtures: the bundled small world, and the `sarbox` CLI binary for equivalence tests."""

import os
import pathlib

import pytest

import sarbox

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def small():
    """The bundled 100 m test world."""
    return sarbox.World.bundled("small")


@pytest.fixture(scope="session")
def sarbox_bin():
    """The CLI binary: $SARBOX_BIN (CI sets it; then it must exist), else target/{release,debug}/sarbox."""
    env = os.environ.get("SARBOX_BIN")
    if env:
        p = pathlib.Path(env)
        assert p.is_file(), f"SARBOX_BIN={env} does not exist: build it with cargo build"
        return p
    for profile in ("release", "debug"):
        p = REPO / "target" / profile / "sarbox"
        if p.is_file():
            return p
    pytest.skip("no sarbox binary: run `cargo build` (or set SARBOX_BIN)")
