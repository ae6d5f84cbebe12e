#!/usr/bin/env bash
# test-wheel.sh [BUILD_DIR]: installs peptflow the way a Python user does and uses it.
#   1. `python3 -m build --wheel --no-isolation` packs a wheel (pyproject.toml; the backend
#      apps/python/build_backend drives the CMake build in BUILD_DIR, default build/ or
#      $PEPTFLOW_BUILD_DIR, reused as it is: only the module and the CLI are (re)built);
#   2. the wheel goes into a fresh venv (--system-site-packages: numpy is Debian's
#      python3-numpy; --no-index: nothing is fetched), which must then have `peptflow`
#      (the command, of the project's version) and `import peptflow` from the venv;
#   3. `pip install .` from the checkout into a second fresh venv, the same checks;
#   4. the README's Python example runs with the installed package and its numbers are
#      checked (median speed of the 60 mm circle at 1 rev/s, the power chain's summary).
# scripts/test.sh (CI) runs it after the Release tests; PEPTFLOW_SKIP_WHEEL=1 skips it there.
# Prints the time and size of each step.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-${PEPTFLOW_BUILD_DIR:-$root/build}}" && pwd)
python=$(sed -n 's/^PEPTFLOW_PYTHON_EXECUTABLE:INTERNAL=//p' "$build/CMakeCache.txt")
if [ -z "$python" ]; then
  echo "test-wheel.sh: $build has no Python module (PEPTFLOW_PYTHON is OFF)" >&2
  exit 1
fi
version=$(sed -n 's/^CMAKE_PROJECT_VERSION:STATIC=//p' "$build/CMakeCache.txt")
work=$(mktemp -d "${TMPDIR:-/tmp}/peptflow-wheel-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
step_start=$SECONDS
step() { echo "test-wheel.sh: $1 took $((SECONDS - step_start)) s"; step_start=$SECONDS; }

"$python" -m build --wheel --no-isolation -C build-dir="$build" -o "$work/dist" "$root" \
  > "$work/build.log" 2>&1 || { cat "$work/build.log"; exit 1; }
wheel=$(ls "$work"/dist/peptflow-"$version"-*.whl)
step "python3 -m build --wheel ($(basename "$wheel"), $(du -k "$wheel" | cut -f1) KiB)"
# The archive itself: every entry in RECORD with its right hash and size, the command
# executable, the module built for this interpreter.
"$python" - "$wheel" "$version" <<'EOF'
import base64, hashlib, sys, sysconfig, zipfile
wheel, version = sys.argv[1], sys.argv[2]
z = zipfile.ZipFile(wheel)
names = set(z.namelist())
record = z.read(f"peptflow-{version}.dist-info/RECORD").decode().splitlines()
listed = {}
for row in record:
    name, digest, size = row.rsplit(",", 2)
    listed[name] = (digest, size)
assert set(listed) == names, f"RECORD and the archive differ: {set(listed) ^ names}"
for name, (digest, size) in listed.items():
    if name.endswith("/RECORD"):
        continue
    data = z.read(name)
    want = "sha256=" + base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    assert (digest, size) == (want, str(len(data))), f"RECORD is wrong for {name}"
script = z.getinfo(f"peptflow-{version}.data/scripts/peptflow")
assert (script.external_attr >> 16) & 0o111, "the peptflow command is not executable"
module = f"peptflow/_core{sysconfig.get_config_var('EXT_SUFFIX')}"
assert module in names, f"no {module} in the wheel"
print(f"test-wheel.sh: {len(names)} entries, RECORD right, {module} for this interpreter")
EOF

# A venv of the interpreter the module was built for, seeing Debian's numpy.
check_venv() {  # check_venv VENV: the command and the package come from VENV
  local venv=$1
  [ -x "$venv/bin/peptflow" ] || { echo "test-wheel.sh: no $venv/bin/peptflow" >&2; exit 1; }
  local got
  got=$("$venv/bin/peptflow" --version)
  [ "$got" = "peptflow $version" ] || { echo "test-wheel.sh: peptflow --version said '$got'" >&2; exit 1; }
  (cd "$work" && "$venv/bin/python" - "$venv" "$version" <<'EOF'
import pathlib, sys
import peptflow
venv, version = pathlib.Path(sys.argv[1]).resolve(), sys.argv[2]
where = pathlib.Path(peptflow.__file__).resolve()
assert venv in where.parents, f"peptflow imported from {where}, not from {venv}"
assert peptflow.__version__ == version, (peptflow.__version__, version)
print(f"test-wheel.sh: import peptflow {peptflow.__version__} from {where.parent}")
EOF
  )
}

installed_kib() {  # what the install added: the package and the command
  du -skc "$1"/lib/python3*/site-packages/peptflow "$1/bin/peptflow" | tail -1 | cut -f1
}
"$python" -m venv --system-site-packages "$work/venv-wheel"
"$work/venv-wheel/bin/pip" install --no-index -q "$wheel"
check_venv "$work/venv-wheel"
step "venv + pip install of the wheel ($(installed_kib "$work/venv-wheel") KiB installed)"

"$python" -m venv --system-site-packages "$work/venv-pip"
"$work/venv-pip/bin/pip" install --no-index -q --config-settings build-dir="$build" "$root" \
  > "$work/pip.log" 2>&1 || { cat "$work/pip.log"; exit 1; }
check_venv "$work/venv-pip"
step "venv + pip install . (from the checkout)"

# The README's Python block, run from the repository (its paths are relative to it) by the
# venv's interpreter; the module must not come from build/python or the source tree.
"$work/venv-wheel/bin/python" - "$root" <<'EOF'
import os, pathlib, re, subprocess, sys
root = pathlib.Path(sys.argv[1])
section = (root / "README.md").read_text().split("## Use it from Python", 1)[1]
code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
run = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, env=env)
assert run.returncode == 0, run.stderr
out = run.stdout
m = re.search(r"(\d+) locations, median speed ([0-9.]+) m/s", out)
rows = re.search(r"peptflow.Table\(lors, (\d+) rows", out)
assert m and rows, out
n, speed, lors = int(m.group(1)), float(m.group(2)), int(rows.group(1))
# One location per whole sample of 200 LoRs; with 200 lines through one point none is
# ill-conditioned, so hardly any sample may be missing.
assert 0.98 * (lors // 200) <= n <= lors // 200, f"{n} locations from {lors} LoRs"
# 2 pi * 60 mm * 1 rev/s = 0.377 m/s. The velocity fit spans 11 locations (~130 ms, 0.8 rad
# of the circle), over which a local fit reads the speed low by (omega T)^2 / 10 = 1.7 %
# (0.371 m/s); 0.012 m/s leaves room for that and the noise of the median.
assert abs(speed - 0.377) < 0.012, f"median speed {speed}"
lever, measured = (float(v) for v in out.strip().splitlines()[-1].split())
# The synthetic experiment was made with the lever-arm power equal to the measured one;
# the test of the power chain asserts agreement within 2 sigma, about 5 % of it here.
assert abs(lever - measured) < 0.05 * abs(measured), (lever, measured)
print(f"test-wheel.sh: README example: {n} locations, median speed {speed} m/s, "
      f"lever arm {lever:.3f} W against measured {measured:.3f} W")
EOF
step "README example with the installed wheel"
