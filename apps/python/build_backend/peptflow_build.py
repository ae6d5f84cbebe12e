"""peptflow's PEP 517 build backend: the wheel comes out of the project's one CMake build.

pyproject.toml names this module (``backend-path``), so ``pip install .`` and
``python3 -m build`` need nothing but the Python standard library, CMake, a compiler and
the Debian packages of scripts/install-deps.sh: no setuptools, no scikit-build, no
download. There is no second build description: the backend

1. configures a CMake build tree (Release, tests off, the Python module on, for the
   interpreter that runs the backend), unless the tree exists already, in which case it is
   reused as it is configured (an existing ``build/`` makes the wheel a matter of seconds);
2. builds the two targets a wheel holds, the module ``peptflow_python`` and the command
   ``peptflow_cli`` (and what they depend on);
3. runs ``cmake --install --component wheel`` into a staging folder: CMake's install rules
   (apps/python/CMakeLists.txt) say what goes into the wheel and strip the binaries;
4. packs the staging folder as a wheel: the package ``peptflow`` at the root, the
   ``peptflow`` executable under ``peptflow-VERSION.data/scripts`` (pip and every
   installer put it into the environment's ``bin``), and the metadata.

The version is CMake's project version (``project(peptflow VERSION ...)`` in the top
CMakeLists.txt), the one number the CLI, the module, the Debian package and summary.json
carry; a reused tree configured with another version is refused.

Config settings (``pip install . --config-settings KEY=VALUE``, ``python3 -m build -C
KEY=VALUE``), each also an environment variable:

    build-dir   PEPTFLOW_WHEEL_BUILD_DIR   CMake build tree (default: build-wheel/ in the source)
    cmake-args  PEPTFLOW_WHEEL_CMAKE_ARGS  extra arguments for the first configure (shell words)
    jobs        PEPTFLOW_WHEEL_JOBS        parallel build jobs (default: CMake's default)
"""
from __future__ import annotations

import base64
import hashlib
import io
import os
import pathlib
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import tempfile
import time
import tomllib
import zipfile

SOURCE = pathlib.Path(__file__).resolve().parents[3]
NAME = "peptflow"
# Entries of the wheel and the sdist carry one fixed time unless SOURCE_DATE_EPOCH says
# otherwise: the same build gives the same archive.
_EPOCH = int(os.environ.get("SOURCE_DATE_EPOCH", "315532800"))  # 1980-01-01, zip's earliest
_ZIP_TIME = time.gmtime(max(_EPOCH, 315532800))[:6]
# The sdist leaves out build trees and local outputs (when git cannot list the files).
_SDIST_SKIP = re.compile(r"^(build[^/]*|demo-output|\.git|\.cache|dist)(/|$)|(^|/)__pycache__(/|$)")


class BuildError(RuntimeError):
    """A step of the build failed; the message names it."""


# --- what the project says about itself -----------------------------------------------------

def project_version(source: pathlib.Path = SOURCE) -> str:
    """The version in ``project(peptflow VERSION x.y.z ...)`` of the top CMakeLists.txt."""
    text = (source / "CMakeLists.txt").read_text(encoding="utf-8")
    m = re.search(r"project\(\s*peptflow\s+VERSION\s+([0-9][0-9.]*)", text)
    if not m:
        raise BuildError(f"{source / 'CMakeLists.txt'}: no 'project(peptflow VERSION x.y.z' line")
    return m.group(1)


def _pyproject(source: pathlib.Path = SOURCE) -> dict:
    with open(source / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["project"]


def metadata_text(source: pathlib.Path = SOURCE) -> str:
    """Core metadata (PKG-INFO / METADATA, version 2.1) from pyproject.toml's [project]."""
    p = _pyproject(source)
    lines = ["Metadata-Version: 2.1", f"Name: {p['name']}", f"Version: {project_version(source)}",
             f"Summary: {p['description']}"]
    if "license" in p:
        lines.append(f"License: {p['license'].get('text', '')}")
    if "requires-python" in p:
        lines.append(f"Requires-Python: {p['requires-python']}")
    for c in p.get("classifiers", []):
        lines.append(f"Classifier: {c}")
    for label, url in p.get("urls", {}).items():
        lines.append(f"Project-URL: {label}, {url}")
    for dep in p.get("dependencies", []):
        lines.append(f"Requires-Dist: {dep}")
    readme = p.get("readme")
    body = ""
    if readme:
        lines.append("Description-Content-Type: text/markdown")
        body = "\n" + (source / readme).read_text(encoding="utf-8")
    return "\n".join(lines) + "\n" + body


def wheel_tag() -> str:
    """The interpreter's tag, e.g. cp311-cp311-linux_x86_64: the module is compiled for it."""
    impl = f"cp{sys.version_info.major}{sys.version_info.minor}"
    platform = sysconfig.get_platform().replace("-", "_").replace(".", "_")
    return f"{impl}-{impl}-{platform}"


# --- settings and running commands ----------------------------------------------------------

def _setting(config_settings, key: str, env: str, default=None):
    value = (config_settings or {}).get(key)
    if isinstance(value, list):  # a key given twice: the last one wins
        value = value[-1]
    return value if value is not None else os.environ.get(env, default)


def _run(args, what: str) -> None:
    print("peptflow_build:", " ".join(shlex.quote(str(a)) for a in args), flush=True)
    try:
        subprocess.run([str(a) for a in args], check=True, stdout=sys.stderr)
    except FileNotFoundError as e:
        raise BuildError(f"{what}: cannot run {args[0]}: {e.strerror} (scripts/install-deps.sh "
                         "installs cmake, ninja and the compiler)") from None
    except subprocess.CalledProcessError as e:
        raise BuildError(f"{what} failed (exit code {e.returncode}): "
                         f"{' '.join(str(a) for a in args)}") from None


def _cache(build: pathlib.Path) -> dict:
    """Entries NAME:TYPE=VALUE of a CMake cache, as {NAME: VALUE}."""
    out = {}
    for line in (build / "CMakeCache.txt").read_text(encoding="utf-8").splitlines():
        m = re.match(r"^([A-Za-z0-9_.+-]+):[A-Z]+=(.*)$", line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def _configure(build: pathlib.Path, config_settings) -> None:
    """A fresh tree: Release, only what a wheel holds, for this interpreter."""
    args = ["cmake", "-S", SOURCE, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
            "-DPEPTFLOW_BUILD_TESTS=OFF", "-DPEPTFLOW_PYTHON=ON",
            f"-DPython_EXECUTABLE={sys.executable}"]
    if shutil.which("ninja"):
        args[1:1] = ["-G", "Ninja"]
    args += shlex.split(_setting(config_settings, "cmake-args", "PEPTFLOW_WHEEL_CMAKE_ARGS", ""))
    _run(args, "CMake configure")


def _check_tree(build: pathlib.Path) -> dict:
    """The tree belongs to this source, builds the module and has this version."""
    cache = _cache(build)
    home = cache.get("CMAKE_HOME_DIRECTORY", "")
    if pathlib.Path(home).resolve() != SOURCE:
        raise BuildError(f"{build}: a CMake tree of {home or 'another source'}, not of {SOURCE}; "
                         "give another build-dir")
    if cache.get("PEPTFLOW_PYTHON", "OFF").upper() not in ("ON", "1", "TRUE", "YES"):
        raise BuildError(f"{build}: PEPTFLOW_PYTHON is OFF in this tree (pybind11-dev, python3-dev "
                         "missing?); reconfigure it with -DPEPTFLOW_PYTHON=ON")
    version = project_version()
    if cache.get("CMAKE_PROJECT_VERSION") not in (None, version):
        raise BuildError(f"{build}: configured for version {cache['CMAKE_PROJECT_VERSION']}, the "
                         f"source says {version}: re-run cmake on it")
    return cache


def _build_and_stage(build: pathlib.Path, stage: pathlib.Path, config_settings) -> None:
    if not (build / "CMakeCache.txt").is_file():
        _configure(build, config_settings)
    else:
        # Re-running configure on an existing tree picks up edits of the CMake files.
        _run(["cmake", build], "CMake re-configure")
    _check_tree(build)
    args = ["cmake", "--build", build, "--target", "peptflow_python", "peptflow_cli"]
    jobs = _setting(config_settings, "jobs", "PEPTFLOW_WHEEL_JOBS")
    if jobs:
        args += ["--parallel", jobs]
    _run(args, "CMake build")
    _run(["cmake", "--install", build, "--component", "wheel", "--prefix", stage, "--strip"],
         "CMake install of the wheel component")


# --- archives --------------------------------------------------------------------------------

def _record_hash(data: bytes) -> str:
    digest = hashlib.sha256(data).digest()
    return "sha256=" + base64.urlsafe_b64encode(digest).rstrip(b"=").decode()


class _Wheel:
    """A wheel being written: entries in order, RECORD last."""

    def __init__(self, path: pathlib.Path):
        self.zip = zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED)
        self.records = []

    def add(self, arcname: str, data: bytes, mode: int = 0o644) -> None:
        info = zipfile.ZipInfo(arcname, _ZIP_TIME)
        info.external_attr = (0o100000 | mode) << 16  # a regular file with these permissions
        info.compress_type = zipfile.ZIP_DEFLATED
        self.zip.writestr(info, data)
        self.records.append(f"{arcname},{_record_hash(data)},{len(data)}")

    def add_file(self, arcname: str, path: pathlib.Path) -> None:
        mode = 0o755 if os.access(path, os.X_OK) else 0o644
        self.add(arcname, path.read_bytes(), mode)

    def close(self, record_name: str) -> None:
        self.records.append(f"{record_name},,")
        info = zipfile.ZipInfo(record_name, _ZIP_TIME)
        info.external_attr = 0o100644 << 16
        self.zip.writestr(info, "\n".join(self.records) + "\n", zipfile.ZIP_DEFLATED)
        self.zip.close()


def _dist_info_files() -> dict:
    return {
        "METADATA": metadata_text().encode(),
        "WHEEL": (f"Wheel-Version: 1.0\nGenerator: peptflow_build {project_version()}\n"
                  f"Root-Is-Purelib: false\nTag: {wheel_tag()}\n").encode(),
        "LICENSE": (SOURCE / "LICENSE").read_bytes(),
    }


def _check_stage(stage: pathlib.Path) -> None:
    package = stage / "wheel" / "platlib" / NAME
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    if not (package / "__init__.py").is_file():
        raise BuildError(f"the install of the wheel component left no {package / '__init__.py'}")
    if not (package / f"_core{suffix}").is_file():
        found = sorted(p.name for p in package.glob("_core*"))
        raise BuildError(f"the module was built as {found or 'nothing'}, not as _core{suffix} for "
                         f"{sys.executable}: use a build-dir configured for this interpreter")
    if not (stage / "wheel" / "scripts" / NAME).is_file():
        raise BuildError("the install of the wheel component left no peptflow executable")


def _pack_wheel(stage: pathlib.Path, wheel_directory: pathlib.Path) -> str:
    version = project_version()
    name = f"{NAME}-{version}-{wheel_tag()}.whl"
    dist_info = f"{NAME}-{version}.dist-info"
    target = wheel_directory / name
    tmp = wheel_directory / f".{name}.tmp-{os.getpid()}"
    wheel = _Wheel(tmp)
    try:
        root = stage / "wheel" / "platlib"
        for path in sorted(p for p in root.rglob("*") if p.is_file()):
            if "__pycache__" not in path.parts:
                wheel.add_file(path.relative_to(root).as_posix(), path)
        scripts = stage / "wheel" / "scripts"
        for path in sorted(p for p in scripts.iterdir() if p.is_file()):
            wheel.add_file(f"{NAME}-{version}.data/scripts/{path.name}", path)
        for fname, data in _dist_info_files().items():
            wheel.add(f"{dist_info}/{fname}", data)
        wheel.close(f"{dist_info}/RECORD")
        os.replace(tmp, target)  # the wheel appears only when complete
    finally:
        if tmp.exists():
            tmp.unlink()
    return name


def _sdist_files() -> list:
    """Files of the source distribution: what git tracks, else the tree without build output."""
    try:
        out = subprocess.run(["git", "-C", SOURCE, "ls-files", "-z"], check=True,
                             capture_output=True).stdout.decode()
        files = [f for f in out.split("\0") if f and (SOURCE / f).is_file()]
        if files:
            return sorted(files)
    except (OSError, subprocess.CalledProcessError):
        pass
    return sorted(p.relative_to(SOURCE).as_posix() for p in SOURCE.rglob("*")
                  if p.is_file() and not _SDIST_SKIP.search(p.relative_to(SOURCE).as_posix()))


# --- the PEP 517 hooks -----------------------------------------------------------------------

def get_requires_for_build_wheel(config_settings=None):
    return []  # the standard library, CMake and Debian's -dev packages: nothing from an index


def get_requires_for_build_sdist(config_settings=None):
    return []


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    dist_info = pathlib.Path(metadata_directory) / f"{NAME}-{project_version()}.dist-info"
    dist_info.mkdir(parents=True, exist_ok=True)
    for fname, data in _dist_info_files().items():
        (dist_info / fname).write_bytes(data)
    return dist_info.name


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    """Configures (or reuses) the CMake tree, builds the module and the CLI, packs the wheel."""
    wheel_directory = pathlib.Path(wheel_directory).resolve()
    wheel_directory.mkdir(parents=True, exist_ok=True)
    build = pathlib.Path(_setting(config_settings, "build-dir", "PEPTFLOW_WHEEL_BUILD_DIR",
                                  SOURCE / "build-wheel"))
    if not build.is_absolute():
        build = SOURCE / build
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="peptflow-wheel-") as tmp:
        stage = pathlib.Path(tmp)
        _build_and_stage(build, stage, config_settings)
        _check_stage(stage)
        name = _pack_wheel(stage, wheel_directory)
    size = (wheel_directory / name).stat().st_size
    print(f"peptflow_build: {name}: {size / 1e6:.1f} MB, built in {time.monotonic() - start:.0f} s "
          f"(CMake tree {build})", file=sys.stderr, flush=True)
    return name


def build_sdist(sdist_directory, config_settings=None):
    """The source tree as NAME-VERSION.tar.gz with PKG-INFO: builds anywhere with CMake."""
    version = project_version()
    name = f"{NAME}-{version}.tar.gz"
    sdist_directory = pathlib.Path(sdist_directory).resolve()
    sdist_directory.mkdir(parents=True, exist_ok=True)
    tmp = sdist_directory / f".{name}.tmp-{os.getpid()}"
    top = f"{NAME}-{version}"

    def normalise(info: tarfile.TarInfo) -> tarfile.TarInfo:
        info.uid = info.gid = 0
        info.uname = info.gname = ""
        info.mtime = _EPOCH
        return info

    try:
        with tarfile.open(tmp, "w:gz", format=tarfile.PAX_FORMAT) as tar:
            for rel in _sdist_files():
                tar.add(SOURCE / rel, arcname=f"{top}/{rel}", recursive=False, filter=normalise)
            data = metadata_text().encode()
            info = normalise(tarfile.TarInfo(f"{top}/PKG-INFO"))
            info.size = len(data)
            info.mode = 0o644
            tar.addfile(info, io.BytesIO(data))
        os.replace(tmp, sdist_directory / name)
    finally:
        if tmp.exists():
            tmp.unlink()
    return name
