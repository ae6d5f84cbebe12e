"""One version number: CMake's project version reaches every place that shows one."""
import importlib.util
import json
import re
import subprocess

import peptflow


def _backend(source_dir):
    path = source_dir / "apps" / "python" / "build_backend" / "peptflow_build.py"
    spec = importlib.util.spec_from_file_location("peptflow_build", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _cmake_version(source_dir):
    text = (source_dir / "CMakeLists.txt").read_text()
    return re.search(r"project\(peptflow VERSION ([0-9.]+)", text).group(1)


def test_module_cli_and_wheel_carry_cmakes_version(source_dir, cli):
    version = _cmake_version(source_dir)
    assert peptflow.__version__ == version
    out = subprocess.run([cli, "--version"], capture_output=True, text=True, check=True).stdout
    assert out == f"peptflow {version}\n"
    backend = _backend(source_dir)
    assert backend.project_version(source_dir) == version
    assert f"\nVersion: {version}\n" in backend.metadata_text(source_dir)


def test_summary_json_carries_it(source_dir, data_dir, scratch):
    peptflow.power(data_dir / "mill" / "experiment.ini", report_dir=scratch)
    summary = json.loads((scratch / "summary.json").read_text())
    assert summary["peptflow_version"] == _cmake_version(source_dir)


def test_changelog_has_an_entry_for_it(source_dir):
    text = (source_dir / "CHANGELOG.md").read_text()
    releases = re.findall(r"^## \[([0-9][0-9.]*)\]", text, re.M)
    assert releases, "CHANGELOG.md has no '## [x.y.z]' entry"
    assert releases[0] == _cmake_version(source_dir), (
        f"the newest CHANGELOG.md entry is {releases[0]}, CMakeLists.txt says "
        f"{_cmake_version(source_dir)}")
