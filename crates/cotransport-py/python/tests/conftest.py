"""Shared fixtures: the workspace root and the `cotransport` command-line binary."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[4]


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    """The workspace's root folder."""
    return ROOT


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The `cotransport` binary: $COTRANSPORT_BIN, or built by `cargo build --release`."""
    given = os.environ.get("COTRANSPORT_BIN")
    if given:
        return pathlib.Path(given)
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "--bin", "cotransport"],
        cwd=ROOT,
        check=True,
    )
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "cotransport"


def run_cli(cli: pathlib.Path, *args: str, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    """Runs the CLI; returns the finished process (output as text)."""
    return subprocess.run(
        [str(cli), *args], input=stdin, capture_output=True, text=True, check=False
    )
