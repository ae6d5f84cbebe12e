"""Shared fixtures of the Python tests (run by CTest with PYTHONPATH=build/python)."""
import os
import pathlib
import uuid

import pytest


def _env(name):
    value = os.environ.get(name)
    if not value:
        pytest.skip(f"{name} is not set (run the tests through ctest)")
    return value


@pytest.fixture(scope="session")
def data_dir():
    return pathlib.Path(_env("PEPTFLOW_DATA_DIR"))


@pytest.fixture(scope="session")
def source_dir():
    return pathlib.Path(_env("PEPTFLOW_SOURCE_DIR"))


@pytest.fixture(scope="session")
def cli():
    return _env("PEPTFLOW_CLI")


@pytest.fixture(scope="session")
def c_library():
    return _env("PEPTFLOW_C_LIBRARY")


@pytest.fixture
def scratch():
    """A fresh folder per test under the build tree's test scratch space."""
    base = pathlib.Path(os.environ.get("PEPTFLOW_TEST_TMP", "/tmp"))
    d = base / f"python-{uuid.uuid4().hex[:12]}"
    d.mkdir(parents=True)
    return d
