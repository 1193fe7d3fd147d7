"""Shared fixtures: the repository's paths and the `corridor` command-line binary."""

import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "examples" / "scenarios"
DLC = SCENARIOS / "double_lane_change.toml"


def _cli():
    """The `corridor` binary: $CORRIDOR_CLI, else the release build of the workspace."""
    candidates = [os.environ.get("CORRIDOR_CLI")]
    target = os.environ.get("CARGO_TARGET_DIR")
    if target:
        candidates.append(os.path.join(target, "release", "corridor"))
    candidates += [str(REPO / "target" / "release" / "corridor"), shutil.which("corridor")]
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return None


@pytest.fixture(scope="session")
def corridor_cli():
    """The CLI binary; in CI its absence is a failure, elsewhere the test is skipped."""
    cli = _cli()
    if cli is None:
        message = "no `corridor` binary: run `cargo build --release -p corridor-cli` or set CORRIDOR_CLI"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return cli


def straight_road(x, y, s):
    """A straight road along +x, 5 m wide."""
    return (x + s, 0.0, 0.0, 2.5, 2.5)


def ten(x, y, k):
    """10 m/s everywhere."""
    return 10.0
