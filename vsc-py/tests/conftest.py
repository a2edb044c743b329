"""Shared fixtures: the command-line tool built beside the module."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def alv_pitch():
    """The path of the ``alv-pitch`` binary (``ALV_PITCH_BIN``, or the
    workspace's dev build), to compare the module with the tool."""
    path = os.environ.get("ALV_PITCH_BIN") or str(ROOT / "target" / "debug" / "alv-pitch")
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        found = shutil.which("alv-pitch")
        if found is None:
            pytest.fail(f"no alv-pitch binary at {path}; run `cargo build -p alv-pitch-cli` (cargo xtask test does)")
        path = found
    return path
