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
    # 2 s of the standard scene: the camera records ~16,800 LoRs/s there (geometric rate
    # model), so ~168 samples of 200 LoRs; the seed is fixed, the band allows a 10 % rate change.
    m = re.search(r"(\d+) locations, median speed ([0-9.]+) m/s \(true 0\.377\)", run.stdout)
    assert m, run.stdout
    assert 150 <= int(m.group(1)) <= 185
    # True speed 2 pi 60 mm x 1 rev/s = 0.377 m/s; the sliding fit over ~1 mm location errors
    # recovers it within a few per cent (4 %).
    assert abs(float(m.group(2)) - 0.377) < 0.015
    # The sample mill (data-samples/mill/truth.json): lever-arm power 63.06 W over its 27 revolutions;
    # its block standard error is ~1 W, so 2 sigma = 2 W; the measured net power comes from
    # the synthetic torque log made with the same power, to its 0.04 W standard error (x 2,
    # plus the lever arm's 2 W between them).
    last = run.stdout.strip().splitlines()[-1].split()
    lever, measured = float(last[0]), float(last[1])
    truth = json.loads((source_dir / "data-samples" / "mill" / "truth.json").read_text())
    assert abs(lever - truth["lever_arm_power_W"]) < 2.0
    assert abs(measured - lever) < 2.0


def test_readme_c_example(source_dir, scratch, c_library):
    """The README's C block, wrapped in a main() that makes 400 LoRs through one point."""
    readme = (source_dir / "README.md").read_text()
    section = readme.split("## Use it from C / MATLAB", 1)[1]
    block = re.search(r"```c\n(.*?)```", section, re.S).group(1)
    includes = "\n".join(l for l in block.splitlines() if l.startswith("#include"))
    body = "\n".join(l for l in block.splitlines() if not l.startswith("#include"))
    program = f"""#include <stdio.h>
#include <stdlib.h>
{includes}
int main(void) {{
  size_t n = 400, i;
  double* lors = malloc(n * 7 * sizeof(double));
  for (i = 0; i < n; ++i) {{ /* lines through (300, 250, 300) between the faces z = 0, 600 */
    double x = 100.0 + (double)(i % 20) * 20.0, y = 50.0 + (double)(i / 20) * 20.0;
    double* r = lors + 7 * i;
    r[0] = (double)i; r[1] = x; r[2] = y; r[3] = 0.0;
    r[4] = 600.0 - x; r[5] = 500.0 - y; r[6] = 600.0;
  }}
{body}
  free(lors);
  return 0;
}}
"""
    src = scratch / "readme_example.c"
    src.write_text(program)
    exe = scratch / "readme_example"
    lib_dir = pathlib.Path(c_library).parent
    subprocess.run(["cc", "-std=c99", "-Wall", "-Werror", "-o", str(exe), str(src),
                    f"-I{source_dir / 'apps' / 'capi'}", f"-L{lib_dir}", "-lpeptflow_c",
                    f"-Wl,-rpath,{lib_dir}"], check=True, capture_output=True, text=True)
    run = subprocess.run([str(exe)], cwd=source_dir, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines()[0] == "2 locations"  # 400 LoRs / 200 per sample
    assert run.stdout.splitlines()[1].startswith("lever arm ")
