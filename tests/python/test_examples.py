"""The documented examples run: docs/examples/power_report.py and the README's Python block."""
import json
import os
import pathlib
import re
import subprocess
import sys

import peptflow

# The children import the same module as this process (PYTHONPATH may be relative).
ENV = dict(os.environ, PYTHONPATH=str(pathlib.Path(peptflow.__file__).resolve().parents[1]))


def test_power_report_example(source_dir, scratch):
    run = subprocess.run([sys.executable, str(source_dir / "docs" / "examples" / "power_report.py"),
                          str(scratch)], capture_output=True, text=True, env=ENV)
    assert run.returncode == 0, run.stderr
    assert "measured net power:" in run.stdout and "lever_arm" in run.stdout
    summary = json.loads((scratch / "report" / "summary.json").read_text())
    assert summary["estimators"]["lever_arm"]["agrees"]
    assert (scratch / "report" / "report.html").is_file()
    assert (scratch / "vtk" / "grid.vtu").is_file()


def test_readme_python_example(source_dir, scratch):
    readme = (source_dir / "README.md").read_text()
    section = readme.split("## Use it from Python", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    run = subprocess.run([sys.executable, "-c", code], cwd=source_dir, capture_output=True,
                         text=True, env=ENV)
    assert run.returncode == 0, run.stderr
    assert "locations" in run.stdout
