"""Tests of scripts/workflow: the campaign file's checks, a run, --skip-existing, the report,
and the Snakemake workflow on the local cores (the sample campaign of data-samples/campaign)."""
import csv
import json
import os
import shutil
import subprocess
import sys

import pytest

SRC = os.environ.get("PEPTFLOW_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
WF = os.path.join(SRC, "scripts", "workflow")
sys.path.insert(0, WF)
import campaign as cp  # noqa: E402

SAMPLE = os.path.join(SRC, "data-samples", "campaign", "campaign.ini")
PEPTFLOW = os.environ.get("PEPTFLOW", "peptflow")


def tool(*args):
    return subprocess.run([sys.executable, os.path.join(WF, "campaign.py"), *args],
                          capture_output=True, text=True)


def write(tmp_path, text):
    p = tmp_path / "c.ini"
    p.write_text(text)
    return str(p)


GOOD = """[campaign]
name = t
factors = speed_rpm, mixture
[run]
name = a
experiment = a.ini
speed_rpm = 40
mixture = 3mm+6mm
"""


@pytest.mark.parametrize("text, line, words", [
    (GOOD + "colour = red\n", 9, "unknown key 'colour'"),
    (GOOD.replace("speed_rpm = 40\n", ""), 4, "without 'speed_rpm'"),
    (GOOD + "[run]\nname = a\nexperiment = b.ini\nspeed_rpm = 1\nmixture = x\n", 10, "used twice"),
    (GOOD.replace("= 40", "= fast"), 7, "is not a number"),
    (GOOD.replace("= 40", "= nan"), 7, "is not a number"),
    (GOOD + "[runs]\n", 9, "unknown section [runs]"),
    (GOOD.replace("name = a", "name = ../a"), 5, "must be 1-64 letters"),
    (GOOD + "speed_rpm = 50\n", 9, "given twice (first on line 7)"),
    ("[campaign]\nfactors = x, x\n[run]\nname = a\nexperiment = a\nx = 1\n", 2, "listed twice"),
    (GOOD + "[dem]\nname = d\nranks = 0\nspeed_rpm = 1\nmixture = m\n", 11, "ranks"),
    (GOOD + "just text\n", 9, "expected 'key = value'"),
])
def test_errors_name_the_line(tmp_path, text, line, words):
    path = write(tmp_path, text)
    with pytest.raises(cp.CampaignError) as e:
        cp.load(path)
    assert f"{path}:{line}:" in str(e.value) and words in str(e.value), str(e.value)
    r = tool("check", path)
    assert r.returncode == 2 and f"{path}:{line}:" in r.stderr


def test_missing_experiment_named(tmp_path):
    path = write(tmp_path, GOOD)
    r = tool("check", path)
    assert r.returncode == 2 and f"{path}:6:" in r.stderr and "a.ini" in r.stderr


def test_not_text_and_empty(tmp_path):
    p = tmp_path / "bin.ini"
    p.write_bytes(b"[campaign]\n\xff\xfe\n")
    with pytest.raises(cp.CampaignError, match="not UTF-8"):
        cp.load(str(p))
    with pytest.raises(cp.CampaignError, match="campaign is empty"):
        cp.load(write(tmp_path, "[campaign]\nname = x\n"))


def test_sample_campaign_lists_runs():
    c = cp.load(SAMPLE)
    cp.check_files(c)
    assert [r.name for r in c.runs] == ["speed40", "speed55", "speed70"]
    assert [r.factors["speed_rpm"] for r in c.runs] == [40.0, 55.0, 70.0]


def truth(run):
    with open(os.path.join(SRC, "data-samples", "campaign", run, "truth.json")) as f:
        return json.load(f)["lever_arm_power_W"]


def test_run_skip_existing_and_report(tmp_path):
    out = str(tmp_path / "out")
    r = tool("run", SAMPLE, out, "--run", "speed40", "--peptflow", PEPTFLOW)
    assert r.returncode == 0, r.stderr
    rec = json.load(open(os.path.join(out, "runs", "speed40", "run.json")))
    assert rec["status"] == "ok" and rec["factors"] == {"speed_rpm": 40.0}
    # The sample's lever arm is the truth of its generator within its statistics (5 %).
    assert rec["lever_arm_power_W"] == pytest.approx(truth("speed40"), rel=0.05)
    summary = os.path.join(out, "runs", "speed40", "summary.json")
    mtime = os.stat(summary).st_mtime_ns
    r = tool("run", SAMPLE, out, "--index", "0", "--skip-existing", "--peptflow", PEPTFLOW)
    assert r.returncode == 0 and "skipped" in r.stdout
    assert os.stat(summary).st_mtime_ns == mtime
    # A report with one of three runs done says which are missing and invents nothing.
    r = tool("report", SAMPLE, out)
    assert r.returncode == 0, r.stderr
    doc = json.load(open(os.path.join(out, "campaign.json")))
    assert doc["missing"] == ["speed55", "speed70"] and len(doc["runs"]) == 1
    page = open(os.path.join(out, "campaign.html")).read()
    assert "<svg" in page and "speed55, speed70" in page


def test_report_bars_are_95_percent_intervals(tmp_path):
    """The report's bars and interval columns are each run's own 95 % half-widths from its
    summary.json; a summary.json without them (an older peptflow) falls back to 2 se, and the
    page names that run."""
    path = write(tmp_path, GOOD + "[run]\nname = b\nexperiment = b.ini\nspeed_rpm = 50\n"
                 "mixture = 3mm\n")
    out = tmp_path / "out"

    def summary(name, new_style):
        cls = {"power_W": 1.0, "stderr_W": 0.1}
        est = {"computed": True, "power_W": 2.0, "stderr_W": 0.2, "per_class": {"3mm": cls}}
        doc = {"measured": {"net_power_W": 2.1, "stderr_W": 0.05},
               "estimators": {"lever_arm": est}, "regime": {}}
        if new_style:
            cls.update(interval95_W=0.1 * 2.045, dof=29)  # t_{0.975,29} = 2.045
            doc["measured"].update(interval95_W=0.05 * 2.093, dof=19)
            doc["headline"] = {"lever_arm": {"interval95_W": 0.2 * 2.002, "dof": 58}}
        os.makedirs(out / "runs" / name)
        (out / "runs" / name / "summary.json").write_text(json.dumps(doc))

    summary("a", True)
    summary("b", False)
    r = tool("report", path, str(out))
    assert r.returncode == 0, r.stderr
    rows = {row["run"]: row for row in csv.DictReader(open(out / "campaign.csv"))}
    assert float(rows["a"]["lever_arm_interval95_W"]) == pytest.approx(0.4004)
    assert float(rows["a"]["3mm_lever_arm_interval95_W"]) == pytest.approx(0.2045)
    assert float(rows["a"]["measured_interval95_W"]) == pytest.approx(0.10465)
    assert float(rows["b"]["lever_arm_interval95_W"]) == pytest.approx(0.4)
    assert float(rows["b"]["measured_interval95_W"]) == pytest.approx(0.1)
    page = open(out / "campaign.html").read()
    assert "95 % intervals" in page and "the summary.json of b has no 95 % intervals" in page
    doc = json.load(open(out / "campaign.json"))
    assert doc["runs"][0]["estimators"]["lever_arm"] == {
        "power_W": 2.0, "stderr_W": 0.2, "interval95_W": pytest.approx(0.4004)}


def test_failed_run_is_an_error(tmp_path):
    exp = tmp_path / "bad.ini"
    exp.write_text("[mill]\ndiameter = -3\n")
    path = write(tmp_path, f"[campaign]\nfactors = s\n[run]\nname = x\nexperiment = {exp}\ns = 1\n")
    r = tool("run", path, str(tmp_path / "out"), "--run", "x", "--peptflow", PEPTFLOW)
    assert r.returncode == 2 and "failed with exit code" in r.stderr
    assert not os.path.exists(tmp_path / "out" / "runs" / "x" / "run.json")


def test_snakemake_local_campaign(tmp_path):
    snakemake = shutil.which("snakemake")
    assert snakemake, "snakemake is installed by scripts/install-deps.sh"
    out = str(tmp_path / "out")
    r = subprocess.run([snakemake, "-s", os.path.join(WF, "Snakefile"), "--cores", "2", "-q",
                        "--directory", str(tmp_path), "--config", f"campaign={SAMPLE}",
                        f"out={out}", f"peptflow={PEPTFLOW}"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = list(csv.DictReader(open(os.path.join(out, "campaign.csv"))))
    assert [row["run"] for row in rows] == ["speed40", "speed55", "speed70"]
    for row in rows:
        p, s = float(row["lever_arm_W"]), float(row["lever_arm_stderr_W"])
        t = truth(row["run"])
        assert abs(p - t) < 3 * s + 0.01 * t, (row["run"], p, s, t)
        # The torque log says the same within its statistics.
        m = float(row["measured_W"])
        assert abs(m - t) < 0.02 * t, (row["run"], m, t)
    # Power rises with speed but less than in proportion (the shoulder rises with speed).
    p = [float(row["lever_arm_W"]) for row in rows]
    assert p[0] < p[1] < p[2] and p[2] / p[0] < 70 / 40


def test_partials_of_recordings_merge_to_one_run(tmp_path):
    """bin -o X.partial per recording (one tracer each), merge: the fields of one bin run."""
    mill = os.path.join(SRC, "data-samples", "mill")
    exp = open(os.path.join(mill, "experiment.ini")).read()
    shutil.copy(os.path.join(mill, "torque.csv"), tmp_path)
    parts = []
    for k in range(3):
        text = exp
        for cls in ("3mm", "6mm"):
            rows = open(os.path.join(mill, f"class_{cls}.csv")).read().splitlines()
            mine = [rows[0]] + [r for r in rows[1:] if r.split(",")[6] == str(k)]
            (tmp_path / f"{cls}_{k}.csv").write_text("\n".join(mine) + "\n")
            text = text.replace(f"data = class_{cls}.csv", f"data = {cls}_{k}.csv")
        (tmp_path / f"exp{k}.ini").write_text(text)
        part = str(tmp_path / f"r{k}.partial")
        r = subprocess.run([PEPTFLOW, "bin", str(tmp_path / f"exp{k}.ini"), "-o", part],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        parts.append(part)
    merged = str(tmp_path / "merged.csv")
    r = subprocess.run([PEPTFLOW, "merge", *parts, "-o", merged], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "3 tracers" in r.stdout
    whole = str(tmp_path / "whole.csv")
    r = subprocess.run([PEPTFLOW, "bin", os.path.join(mill, "experiment.ini"), "-o", whole],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    a, b = list(csv.DictReader(open(whole))), list(csv.DictReader(open(merged)))
    assert len(a) == len(b) > 100
    for x, y in zip(a, b):
        for key in x:
            if key == "class":
                assert x[key] == y[key]
            else:
                assert float(y[key]) == pytest.approx(float(x[key]), rel=1e-9, abs=1e-12), key
    # A partial of another layout is refused, naming the file; the output is not written.
    (tmp_path / "exp9.ini").write_text((tmp_path / "exp0.ini").read_text().replace("nr = 15", "nr = 14"))
    odd = str(tmp_path / "odd.partial")
    assert subprocess.run([PEPTFLOW, "bin", str(tmp_path / "exp9.ini"), "-o", odd],
                          capture_output=True).returncode == 0
    out = str(tmp_path / "never.csv")
    r = subprocess.run([PEPTFLOW, "merge", parts[0], odd, "-o", out], capture_output=True, text=True)
    assert r.returncode != 0 and "odd.partial" in r.stderr and "grid layout" in r.stderr
    assert not os.path.exists(out)
    r = subprocess.run([PEPTFLOW, "merge", parts[0], "-o", parts[0]], capture_output=True, text=True)
    assert r.returncode == 2 and "also an input" in r.stderr


def test_dem_run_is_a_job_of_the_campaign(tmp_path):
    """A [dem] run: LIGGGHTS simulates the tiny mill, make_sample.py makes its experiment, then
    peptflow power; the lever arm of the virtual-PEPT tracers agrees with the shell torque."""
    path = write(tmp_path, """[campaign]
name = dem sweep
factors = speed_fraction
[dem]
name = tiny70
preset = tiny
set = speed=0.7, tracer_stride=10
ranks = 1
begin = 0.2
tracers_per_class = 2
speed_fraction = 0.7
""")
    out = str(tmp_path / "out")
    r = tool("run", path, out, "--run", "tiny70", "--peptflow", PEPTFLOW)
    assert r.returncode == 0, r.stderr + open(os.path.join(out, "runs", "tiny70", "run.log")).read()
    rec = json.load(open(os.path.join(out, "runs", "tiny70", "run.json")))
    summary = json.load(open(os.path.join(out, "runs", "tiny70", "summary.json")))
    assert summary["regime"]["fraction_of_critical"] == pytest.approx(0.7, abs=0.02)
    lever = summary["estimators"]["lever_arm"]
    # One revolution of a few hundred beads, two tracers a class: no time block and no tracer
    # jackknife gives an error, so none is stated (null, never 0 W); the lever arm of four beads
    # over one revolution is within 15 % of the shell power (the case is deterministic: 5 %).
    assert lever["error_determined"] is False and lever["stderr_W"] is None
    assert lever["power_W"] == pytest.approx(rec["measured_net_power_W"], rel=0.15)
    # A second run reuses the simulated case (case.done) and the experiment made from it.
    case_log = os.path.join(out, "dem", "tiny70", "case", "log.liggghts")
    mtime = os.stat(case_log).st_mtime_ns
    r = tool("run", path, out, "--run", "tiny70", "--peptflow", PEPTFLOW)
    assert r.returncode == 0 and os.stat(case_log).st_mtime_ns == mtime
