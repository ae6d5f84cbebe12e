#!/usr/bin/env python3
"""Compares two output folders written by scripts/sample-outputs.sh (two builds, same inputs).

Usage: scripts/compare-outputs.py BEFORE AFTER

Every file must exist on both sides with the same content, after masking what legitimately
varies between runs: the output folder's own path, wall times and rates ("in 0.03 s",
"2.6e+06 LoRs/s"), and the version line. HDF5 files are compared through `h5dump` when it
is installed (hdf5-tools), byte for byte otherwise. Prints each difference and exits 1 if
there is any.
"""
import difflib
import pathlib
import re
import shutil
import subprocess
import sys

VOLATILE = [
    (re.compile(r"in [0-9.]+(e[-+]?[0-9]+)? s\b"), "in T s"),
    (re.compile(r"[0-9.]+(e[-+]?[0-9]+)? (LoRs|locations|rows|events)/s"), r"R \2/s"),
    (re.compile(r"\b[0-9.]+ (ms|s) wall\b"), r"T \1 wall"),
    (re.compile(r"\([0-9.]+(e[-+]?[0-9]+)? s,"), "(T s,"),
]


def normalise(text, root):
    text = text.replace(str(root), "OUT")
    for pat, rep in VOLATILE:
        text = pat.sub(rep, text)
    return text.splitlines()


def content(path, root):
    if path.suffix == ".h5":
        if shutil.which("h5dump"):
            res = subprocess.run(["h5dump", str(path)], capture_output=True, text=True)
            return normalise(res.stdout.replace(str(path), "FILE"), root)
        return [path.read_bytes().hex()]
    try:
        return normalise(path.read_text(encoding="utf-8"), root)
    except UnicodeDecodeError:
        return [path.read_bytes().hex()]


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    a, b = (pathlib.Path(p).resolve() for p in sys.argv[1:])
    fa = {p.relative_to(a) for p in a.rglob("*") if p.is_file()}
    fb = {p.relative_to(b) for p in b.rglob("*") if p.is_file()}
    bad = 0
    for rel in sorted(fa ^ fb):
        print(f"only in {'BEFORE' if rel in fa else 'AFTER'}: {rel}")
        bad += 1
    for rel in sorted(fa & fb):
        ca, cb = content(a / rel, a), content(b / rel, b)
        if ca != cb:
            bad += 1
            print(f"differs: {rel}")
            for line in list(difflib.unified_diff(ca, cb, lineterm="", n=0))[2:12]:
                print("    " + line[:200])
    print(f"compare-outputs: {len(fa & fb)} files compared, {bad} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
