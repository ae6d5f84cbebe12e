#!/usr/bin/env python3
"""Prints the library's module graph: which module includes which (lib/ and apps/).

Usage: scripts/module-graph.py [--dot] [--check]

The modules and the dependencies each may have are declared in lib/modules.cmake
(`peptflow_module(NAME DEPS ...)`, bottom to top); the build enforces them with include
views (cmake/PeptflowModules.cmake). This script reads the `#include "peptflow/MODULE/..."`
lines (and private `#include "MODULE/..."` ones) of every module's sources and public
headers, and of every app, and prints one line per module: its declared dependencies and
the ones its includes use. --dot prints Graphviz instead. --check exits 1 if a module
includes a module it may not use, the declared graph has a cycle, or an app includes a
private header of the library.
"""
import argparse
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
INCLUDE = re.compile(r'^\s*#\s*include\s+"(?:peptflow/)?([a-z_]+)/', re.M)
PRIVATE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/[^"]+"', re.M)
DECL = re.compile(r"peptflow_module\((\w+)((?:\s+[^)]*)?)\)")
EXTS = {".cpp", ".hpp", ".h", ".c"}


def declared():
    text = (ROOT / "lib" / "modules.cmake").read_text()
    text = "\n".join(line.split("#", 1)[0] for line in text.splitlines())
    mods = {}
    for name, rest in DECL.findall(text):
        words = rest.split()
        deps, mode = [], None
        for w in words:
            if w in ("DEPS", "LIBS"):
                mode = w
            elif mode == "DEPS":
                deps.append(w)
        mods[name] = deps
    return mods


def files_of(module):
    out = []
    for top in (ROOT / "lib" / "include" / "peptflow" / module, ROOT / "lib" / "src" / module):
        if top.is_dir():
            out += [p for p in sorted(top.rglob("*")) if p.suffix in EXTS and p.is_file()]
    return out


def used(paths, modules):
    deps = {}
    for p in paths:
        for m in INCLUDE.findall(p.read_text(errors="replace")):
            if m in modules:
                deps.setdefault(m, []).append(p.relative_to(ROOT).as_posix())
    return deps


def cycle(mods):
    state = {}

    def visit(m, stack):
        state[m] = 1
        for d in mods.get(m, []):
            if state.get(d) == 1:
                return stack + [m, d]
            if d not in state:
                c = visit(d, stack + [m])
                if c:
                    return c
        state[m] = 2
        return None

    for m in mods:
        if m not in state:
            c = visit(m, [])
            if c:
                return c
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dot", action="store_true", help="print Graphviz dot")
    ap.add_argument("--check", action="store_true", help="exit 1 on an undeclared dependency")
    args = ap.parse_args()
    mods = declared()
    actual = {m: used(files_of(m), mods) for m in mods}
    apps = sorted(p.name for p in (ROOT / "apps").iterdir() if p.is_dir())
    app_use = {}
    problems = []
    for a in apps:
        paths = [p for p in sorted((ROOT / "apps" / a).rglob("*")) if p.suffix in EXTS]
        app_use[a] = used(paths, mods)
        for p in paths:
            for m in PRIVATE.findall(p.read_text(errors="replace")):
                if m in mods and not (ROOT / "lib" / "include" / "peptflow" / m).is_dir():
                    continue
                if m in mods:
                    problems.append(f"apps/{a}: {p.relative_to(ROOT)} includes a private "
                                    f"header of {m}")
    for m, deps in actual.items():
        for d, where in deps.items():
            if d != m and d not in mods[m]:
                problems.append(f"{m} includes {d}, which it may not use ({where[0]})")
    c = cycle(mods)
    if c:
        problems.append("cycle in lib/modules.cmake: " + " -> ".join(c))
    if args.dot:
        print("digraph peptflow {\n  rankdir=BT;\n  node [shape=box];")
        for m, deps in mods.items():
            for d in deps:
                style = "" if d in actual[m] else " [style=dashed]"
                print(f"  {m} -> {d}{style};")
        for a, deps in app_use.items():
            print(f'  "apps/{a}" [shape=ellipse];')
            for d in sorted(deps):
                print(f'  "apps/{a}" -> {d} [color=gray];')
        print("}")
    else:
        print("module        may use (declared)                             includes")
        for m, deps in mods.items():
            inc = sorted(d for d in actual[m] if d != m)
            print(f"{m:<13} {' '.join(deps) or '-':<46} {' '.join(inc) or '-'}")
        for a, deps in app_use.items():
            print(f"{'apps/' + a:<13} {'':<46} {' '.join(sorted(deps))}")
    for p in problems:
        print("module-graph: " + p, file=sys.stderr)
    if args.check:
        return 1 if problems else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
