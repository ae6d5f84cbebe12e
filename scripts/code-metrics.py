#!/usr/bin/env python3
"""Prints the largest source files and functions of lib/ and apps/ (lines), for reviews.

Usage: scripts/code-metrics.py [--top N] [--max-function L] [--max-file L] [--check]

Function extents come from Universal Ctags (its `end` field); lambdas are skipped.
With --check, exits 1 when a file or function exceeds the limits, except files listed
in scripts/code-metrics-exceptions.txt (cohesive kernels, each with its reason).
"""
import argparse
import json
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
SOURCES = ("lib", "apps")
EXTS = {".cpp", ".hpp", ".h", ".c"}


def sources():
    out = []
    for top in SOURCES:
        for p in sorted((ROOT / top).rglob("*")):
            if p.suffix in EXTS and p.is_file():
                out.append(p)
    return out


def functions(paths):
    cmd = ["ctags", "-o", "-", "--fields=+ne", "--c++-kinds=f", "--c-kinds=f",
           "--output-format=json"] + [str(p) for p in paths]
    res = subprocess.run(cmd, capture_output=True, text=True, check=True)
    for line in res.stdout.splitlines():
        tag = json.loads(line)
        if tag.get("_type") != "tag" or "end" not in tag or tag["name"].startswith("__anon"):
            continue
        rel = pathlib.Path(tag["path"]).resolve().relative_to(ROOT)
        scope = tag.get("scope", "")
        name = f"{scope.split('::')[-1]}::{tag['name']}" if tag.get("scopeKind") == "class" else tag["name"]
        yield tag["end"] - tag["line"] + 1, f"{rel}:{tag['line']}", name


def exceptions():
    f = ROOT / "scripts" / "code-metrics-exceptions.txt"
    if not f.exists():
        return set()
    return {l.split()[0] for l in f.read_text().splitlines() if l.strip() and not l.startswith("#")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--max-file", type=int, default=600)
    ap.add_argument("--max-function", type=int, default=120)
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    paths = sources()
    files = sorted(((sum(1 for _ in p.open(encoding="utf-8", errors="replace")), str(p.relative_to(ROOT)))
                    for p in paths), reverse=True)
    funcs = sorted(functions(paths), reverse=True)
    print(f"{'lines':>6}  file")
    for n, f in files[:a.top]:
        print(f"{n:>6}  {f}")
    print(f"\n{'lines':>6}  function")
    for n, where, name in funcs[:a.top]:
        print(f"{n:>6}  {name} ({where})")
    if not a.check:
        return 0
    allowed = exceptions()
    bad = [f"file {f}: {n} lines > {a.max_file}" for n, f in files if n > a.max_file and f not in allowed]
    bad += [f"function {name} ({where}): {n} lines > {a.max_function}"
            for n, where, name in funcs if n > a.max_function and where.split(":")[0] not in allowed]
    for b in bad:
        print("code-metrics: " + b, file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
