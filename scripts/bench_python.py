#!/usr/bin/env python3
"""Python overhead of peptflow.reconstruct against the C++ library, in one run.

Simulates the standard scene (same seed, so the same LoRs as the C++ program), then
alternates K rounds of: R timed calls of peptflow.reconstruct on the in-memory (n, 7) numpy
array, then the C++ benchmark program (R timed calls of reconstruct::birmingham on the same
LoRs); then R more Python calls. Interleaving spreads the load of a shared machine over
both sides. Prints a Markdown table: best and median seconds of each side and the
ratio of throughputs Python / C++ (1.0 = no overhead; target >= 0.95).

Usage: bench_python.py BENCH_PROGRAM [--lors N] [--threads T] [--repeat R] [--rounds K] [--seed S]
(PYTHONPATH must reach the peptflow module, e.g. build/python.)
"""
import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import peptflow


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bench")
    ap.add_argument("--lors", type=int, default=10_000_000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()

    lors = peptflow.simulate(["circle centre=300,250,300 radius=60 rev_per_s=1"],
                             max_lors=a.lors, seed=a.seed, threads=a.threads)
    rows = np.ascontiguousarray(lors.data)  # already C-contiguous float64: no copy
    assert rows.base is lors.data.base or rows is lors.data

    def python_runs():
        out, checksum = [], None
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            loc = peptflow.reconstruct(rows, threads=a.threads)
            out.append(time.perf_counter() - t0)
            checksum = float(np.sum(loc["x"]))
        return out, checksum

    py, cpp = [], []
    for _ in range(a.rounds):
        t, py_sum = python_runs()
        py += t
        run = subprocess.run([a.bench, "--lors", str(a.lors), "--seed", str(a.seed),
                              "--threads", str(a.threads), "--repeat", str(a.repeat)],
                             check=True, capture_output=True, text=True)
        lines = dict(l.split(":", 1) for l in run.stdout.splitlines() if ":" in l)
        cpp += [float(v) for v in lines["seconds"].split()]
        cpp_sum = float(lines["checksum"])
        # Same LoRs, same locations: the sums of x agree up to the order of summation.
        if abs(py_sum - cpp_sum) > 1e-9 * max(1.0, abs(cpp_sum)):
            sys.exit(f"checksums differ: Python {py_sum} vs C++ {cpp_sum}: not the same work")
    py += python_runs()[0]

    n = len(rows)
    load = os.getloadavg()[0]
    print(f"{n:,} LoRs, {a.threads} threads, {len(cpp)} C++ runs, {len(py)} Python runs "
          f"(interleaved), load average {load:.1f} on {os.cpu_count()} cores\n")
    print("| side | best (s) | median (s) | best LoRs/s |")
    print("|---|---|---|---|")
    for name, t in (("C++ reconstruct::birmingham", cpp), ("Python peptflow.reconstruct", py)):
        print(f"| {name} | {min(t):.3f} | {statistics.median(t):.3f} | {n / min(t):.3g} |")
    print(f"\nthroughput ratio Python / C++: best {min(cpp) / min(py):.3f}, "
          f"median {statistics.median(cpp) / statistics.median(py):.3f} (target >= 0.95)")


if __name__ == "__main__":
    main()
