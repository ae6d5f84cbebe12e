#!/usr/bin/env python3
"""Campaigns of mill experiments: the campaign file, one run per experiment, the campaign report.

A campaign file (INI, the syntax of experiment files: `[section]`, `key = value`, comments
after '#' or ';') lists the experiments of a campaign and what varies between them:

    [campaign]
    name = speed series          # shown in the report
    factors = speed_rpm, repeat  # what varies; every run gives a value for each
    x = speed_rpm                # the factor on the report's x axis (default: the first)

    [run]                        # one section per experiment
    name = speed40               # a unique name: the run's folder under OUT/runs/
    experiment = speed40/experiment.ini   # relative to the campaign file
    speed_rpm = 40
    repeat = 1

or, for a DEM case simulated as part of the campaign (scripts/dem/run_case.sh, then the
experiment made from it by scripts/dem/make_sample.py):

    [dem]
    name = dem70
    preset = lab
    set = speed_fraction=0.7, fill=0.3   # make_case.py --set KEY=VALUE, comma separated
    ranks = 2                            # MPI ranks of the LIGGGHTS run (1: no mpirun)
    speed_rpm = 54.6

Commands (standard library only; errors name the file and line and exit 2):
    campaign.py check CAMPAIGN                  checks the file and that the experiments exist
    campaign.py list CAMPAIGN [--json]          the runs, one a line (or JSON)
    campaign.py run CAMPAIGN OUT (--run NAME | --index I) [--peptflow BIN] [--skip-existing]
    campaign.py report CAMPAIGN OUT             OUT/campaign.{html,csv,json} from OUT/runs/*/
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time

NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
RUN_KEYS = {"name", "experiment"}
DEM_KEYS = {"name", "preset", "set", "ranks", "begin", "tracers_per_class"}


class CampaignError(Exception):
    """An error in a campaign file or a run: the message names the file (and line)."""


class Run:
    def __init__(self, kind, path, line):
        self.kind = kind  # "run" or "dem"
        self.path = path
        self.line = line
        self.keys = {}  # key -> (value, line)
        self.factors = {}

    @property
    def name(self):
        return self.keys["name"][0]

    def where(self, key=None):
        line = self.keys[key][1] if key in self.keys else self.line
        return f"{self.path}:{line}"

    def experiment(self, out):
        """The experiment file this run analyses (a DEM run's is made inside OUT)."""
        if self.kind == "run":
            return resolve(self.path, self.keys["experiment"][0])
        return os.path.join(out, "dem", self.name, "experiment", "experiment.ini")

    def to_json(self, out=None):
        d = {"name": self.name, "kind": self.kind, "factors": self.factors}
        if self.kind == "run":
            d["experiment"] = resolve(self.path, self.keys["experiment"][0])
        else:
            d.update({k: v for k, (v, _) in self.keys.items() if k in DEM_KEYS and k != "name"})
        return d


class Campaign:
    def __init__(self, path):
        self.path = path
        self.name = ""
        self.factors = []
        self.x = None
        self.runs = []


def resolve(base_file, value):
    return value if os.path.isabs(value) else os.path.normpath(
        os.path.join(os.path.dirname(os.path.abspath(base_file)), value))


def parse_number(text):
    """A finite decimal number, or None (strict: no trailing garbage, no nan/inf)."""
    if not re.fullmatch(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", text):
        return None
    v = float(text)
    return v if math.isfinite(v) else None


def read_sections(path):
    """[(section, line, {key: (value, line)})] of an INI file; errors name the line."""
    try:
        with open(path, "rb") as f:
            data = f.read(1 << 20 + 1)
    except OSError as e:
        raise CampaignError(f"{path}: cannot read the campaign file: {e.strerror}")
    if len(data) > 1 << 20:
        raise CampaignError(f"{path}: larger than 1 MiB: not a campaign file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise CampaignError(f"{path}: byte {e.start}: not UTF-8 text")
    sections = []
    for no, raw in enumerate(text.splitlines(), 1):
        line = re.split(r"[#;]", raw, maxsplit=1)[0].strip()
        if not line:
            continue
        m = re.fullmatch(r"\[\s*([A-Za-z_]+)\s*\]", line)
        if m:
            sections.append((m.group(1).lower(), no, {}))
            continue
        if "=" not in line:
            raise CampaignError(f"{path}:{no}: expected 'key = value' or '[section]'")
        if not sections:
            raise CampaignError(f"{path}:{no}: a key before the first [section]")
        key, value = (s.strip() for s in line.split("=", 1))
        key = key.lower()
        if not re.fullmatch(r"[a-z_][a-z0-9_]*", key):
            raise CampaignError(f"{path}:{no}: '{key[:40]}' is not a key name")
        if not value:
            raise CampaignError(f"{path}:{no}: '{key}' has no value")
        if key in sections[-1][2]:
            raise CampaignError(
                f"{path}:{no}: '{key}' given twice (first on line {sections[-1][2][key][1]})")
        sections[-1][2][key] = (value, no)
    return sections


def load(path):
    """The campaign in `path`, checked (but not its experiment files)."""
    c = Campaign(path)
    seen_campaign = False
    for name, line, keys in read_sections(path):
        if name == "campaign":
            if seen_campaign:
                raise CampaignError(f"{path}:{line}: a second [campaign] section")
            seen_campaign = True
            for key, (value, no) in keys.items():
                if key == "name":
                    c.name = value
                elif key == "factors":
                    c.factors = [f.strip().lower() for f in value.split(",")]
                    for f in c.factors:
                        if not re.fullmatch(r"[a-z_][a-z0-9_]*", f) or f in RUN_KEYS | DEM_KEYS:
                            raise CampaignError(f"{path}:{no}: '{f[:40]}' cannot be a factor name")
                    if len(set(c.factors)) != len(c.factors):
                        raise CampaignError(f"{path}:{no}: a factor is listed twice")
                elif key == "x":
                    c.x = (value.lower(), no)
                else:
                    raise CampaignError(f"{path}:{no}: unknown key '{key}' in [campaign]"
                                        " (name, factors, x)")
        elif name in ("run", "dem"):
            run = Run(name, path, line)
            run.keys = keys
            c.runs.append(run)
        else:
            raise CampaignError(f"{path}:{line}: unknown section [{name}] (campaign, run, dem)")
    if not seen_campaign:
        raise CampaignError(f"{path}: no [campaign] section")
    if not c.runs:
        raise CampaignError(f"{path}: no [run] or [dem] section: the campaign is empty")
    if c.x is not None:
        if c.x[0] not in c.factors:
            raise CampaignError(f"{path}:{c.x[1]}: x = {c.x[0][:40]} is not one of the factors")
        c.x = c.x[0]
    elif c.factors:
        c.x = c.factors[0]
    names = {}
    for run in c.runs:
        check_run(c, run, names)
    return c


def check_run(c, run, names):
    allowed = (RUN_KEYS if run.kind == "run" else DEM_KEYS) | set(c.factors)
    for key, (value, no) in run.keys.items():
        if key not in allowed:
            hint = ", ".join(sorted(allowed))
            raise CampaignError(f"{run.path}:{no}: unknown key '{key}' in [{run.kind}] ({hint};"
                                " a factor must be declared in [campaign] factors)")
    required = ["name"] + (["experiment"] if run.kind == "run" else [])
    for key in required + c.factors:
        if key not in run.keys:
            raise CampaignError(f"{run.path}:{run.line}: [{run.kind}] without '{key}'")
    name, no = run.keys["name"]
    if not NAME_RE.match(name):
        raise CampaignError(f"{run.path}:{no}: run name '{name[:40]}' must be 1-64 letters, digits,"
                            " '_', '.' or '-' (it names a folder)")
    if name in names:
        raise CampaignError(f"{run.path}:{no}: run name '{name}' used twice (first on line"
                            f" {names[name]})")
    names[name] = no
    for f in c.factors:
        value, _ = run.keys[f]
        num = parse_number(value)
        run.factors[f] = num if num is not None else value
    if c.x is not None and not isinstance(run.factors[c.x], float):
        raise CampaignError(f"{run.where(c.x)}: {c.x} = '{run.keys[c.x][0][:40]}' is not a"
                            " number (it is the report's x axis)")
    if run.kind == "dem":
        ranks = run.keys.get("ranks", ("1", run.line))
        if not re.fullmatch(r"[1-9][0-9]{0,3}", ranks[0]):
            raise CampaignError(f"{run.path}:{ranks[1]}: ranks must be a whole number 1..9999")
        for item in run.keys.get("set", ("", 0))[0].split(","):
            if item.strip() and not re.fullmatch(r"[a-z_][a-z0-9_]*=[^=\s]+", item.strip()):
                raise CampaignError(f"{run.where('set')}: '{item.strip()[:40]}' is not KEY=VALUE")


def check_files(c):
    for run in c.runs:
        if run.kind == "run":
            exp = run.experiment(None)
            if not os.path.isfile(exp):
                raise CampaignError(f"{run.where('experiment')}: experiment file '{exp}' not found")


def find_run(c, name=None, index=None):
    if index is not None:
        if not 0 <= index < len(c.runs):
            raise CampaignError(f"{c.path}: run index {index} outside 0..{len(c.runs) - 1}")
        return c.runs[index]
    for run in c.runs:
        if run.name == name:
            return run
    raise CampaignError(f"{c.path}: no run named '{name}'")


# ----------------------------------------------------------------------------------------------
# Running one run


def write_atomic(path, text):
    """Writes `text` to `path` through a temporary file in the same folder, then renames it."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=folder)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def fingerprint(path):
    st = os.stat(path)
    return {"path": os.path.abspath(path), "size": st.st_size, "mtime_ns": st.st_mtime_ns}


def is_done(run_dir, experiment):
    """True when run_dir holds a finished run of this experiment file, unchanged since."""
    try:
        with open(os.path.join(run_dir, "run.json")) as f:
            done = json.load(f)
        return (done.get("status") == "ok" and os.path.isfile(os.path.join(run_dir, "summary.json"))
                and done.get("experiment") == fingerprint(experiment))
    except (OSError, ValueError):
        return False


def call(cmd, log):
    """Runs cmd with its output appended to `log`; raises CampaignError naming it on failure."""
    with open(log, "a") as f:
        f.write("$ " + " ".join(cmd) + "\n")
        f.flush()
        rc = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT)
    if rc != 0:
        raise CampaignError(f"'{' '.join(cmd)}' failed with exit code {rc} (its output: {log})")


def make_dem_experiment(run, out, log):
    """Simulates a [dem] run's LIGGGHTS case and makes its experiment (skipped when present)."""
    here = os.path.dirname(os.path.abspath(__file__))
    dem = os.path.join(os.path.dirname(here), "dem")
    base = os.path.join(out, "dem", run.name)
    case = os.path.join(base, "case")
    if not os.path.isfile(os.path.join(case, "case.done")):
        cmd = [os.path.join(dem, "run_case.sh"), case,
               "--preset", run.keys.get("preset", ("tiny", 0))[0],
               "--np", run.keys.get("ranks", ("1", 0))[0]]
        for item in run.keys.get("set", ("", 0))[0].split(","):
            if item.strip():
                cmd += ["--set", item.strip()]
        call(cmd, log)
        write_atomic(os.path.join(case, "case.done"), "ok\n")
    exp_dir = os.path.join(base, "experiment")
    if not os.path.isfile(os.path.join(exp_dir, "experiment.ini")):
        cmd = [sys.executable, os.path.join(dem, "make_sample.py"), case, exp_dir, "--experiment"]
        if "begin" in run.keys:
            cmd += ["--begin", run.keys["begin"][0]]
        if "tracers_per_class" in run.keys:
            cmd += ["--tracers-per-class", run.keys["tracers_per_class"][0]]
        call(cmd, log)


def run_one(c, run, out, peptflow, skip_existing):
    """Runs `peptflow power` on one run's experiment into OUT/runs/NAME; returns run.json."""
    run_dir = os.path.join(out, "runs", run.name)
    os.makedirs(run_dir, exist_ok=True)
    log = os.path.join(run_dir, "run.log")
    if run.kind == "dem":
        make_dem_experiment(run, out, log)
    experiment = run.experiment(out)
    if not os.path.isfile(experiment):
        raise CampaignError(f"{run.where('experiment')}: experiment file '{experiment}' not found")
    if skip_existing and is_done(run_dir, experiment):
        return None
    start = time.monotonic()
    call([peptflow, "power", experiment, "-o", run_dir, "--no-bench"], log)
    with open(os.path.join(run_dir, "summary.json")) as f:
        summary = json.load(f)
    record = {
        "campaign": c.name, "name": run.name, "kind": run.kind, "factors": run.factors,
        "status": "ok", "wall_s": round(time.monotonic() - start, 3),
        "experiment": fingerprint(experiment),
        "peptflow_version": summary.get("peptflow_version"),
        "measured_net_power_W": summary.get("measured", {}).get("net_power_W"),
        "lever_arm_power_W": summary.get("estimators", {}).get("lever_arm", {}).get("power_W"),
    }
    write_atomic(os.path.join(run_dir, "run.json"), json.dumps(record, indent=2) + "\n")
    return record


def default_peptflow():
    here = os.path.dirname(os.path.abspath(__file__))
    built = os.path.join(os.path.dirname(os.path.dirname(here)), "build", "apps", "peptflow",
                         "peptflow")
    return os.environ.get("PEPTFLOW", built if os.access(built, os.X_OK) else "peptflow")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="campaign.py", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("check", help="check the campaign file and that its experiments exist")
    p.add_argument("campaign")
    p = sub.add_parser("list", help="the runs of the campaign")
    p.add_argument("campaign")
    p.add_argument("--json", action="store_true")
    p = sub.add_parser("run", help="run one experiment of the campaign")
    p.add_argument("campaign")
    p.add_argument("out")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--run", help="the run's name")
    g.add_argument("--index", type=int, help="the run's index (a Slurm array task id)")
    p.add_argument("--peptflow", default=None, help="the peptflow binary (default: $PEPTFLOW,"
                   " the build tree's, or peptflow on PATH)")
    p.add_argument("--skip-existing", action="store_true",
                   help="do nothing when the run's results exist for the unchanged experiment file")
    p = sub.add_parser("report", help="the campaign report from the runs' summaries")
    p.add_argument("campaign")
    p.add_argument("out")
    args = ap.parse_args(argv)
    try:
        c = load(args.campaign)
        if args.command == "check":
            check_files(c)
            print(f"{args.campaign}: {len(c.runs)} runs, factors {', '.join(c.factors) or '(none)'}")
        elif args.command == "list":
            if args.json:
                print(json.dumps([r.to_json() for r in c.runs], indent=2))
            else:
                for r in c.runs:
                    print(r.name)
        elif args.command == "run":
            run = find_run(c, args.run, args.index)
            rec = run_one(c, run, args.out, args.peptflow or default_peptflow(), args.skip_existing)
            print(f"{run.name}: " + ("results exist, skipped" if rec is None else
                                     f"done in {rec['wall_s']:.1f} s"))
        elif args.command == "report":
            import campaign_report
            paths = campaign_report.write(c, args.out)
            print("campaign report: " + paths[0])
    except CampaignError as e:
        print(f"campaign.py: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
