"""Shared fixtures of the Python tests (ctest python.tests): the hosmid CLI and short
simulated records (3 s at 1 kHz keep the whole suite within seconds)."""

import os
import pathlib
import subprocess

import pytest

import hosmid


def _cli_path():
    folder = os.environ.get("HOSMID_BIN")
    if folder:
        return pathlib.Path(folder) / "hosmid"
    return pathlib.Path(__file__).resolve().parents[2] / "build" / "bin" / "hosmid"


@pytest.fixture(scope="session")
def cli():
    """Runs `hosmid ARGS…`; returns the CompletedProcess (text, not checked)."""
    path = _cli_path()
    if not path.exists():
        pytest.skip(f"the hosmid program is not built ({path})")

    def run(*args):
        return subprocess.run([str(path), *map(str, args)], capture_output=True, text=True)
    return run


@pytest.fixture(scope="session")
def record_csv(tmp_path_factory):
    """3 s of the multisine at 1 kHz with 1e-6 rad noise, written by the module."""
    path = tmp_path_factory.mktemp("records") / "multisine.csv"
    hosmid.simulate(duration=3.0, rate=1000.0, noise=1e-6, seed=7).write(str(path))
    return path
