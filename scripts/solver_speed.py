#!/usr/bin/env python3
"""Times `loopbench solve` engines on pose graphs, interleaved, and writes one JSON with every run's report.

Usage: scripts/solver_speed.py --loopbench BIN --out DIR [--runs 5] [--engines E,...] INPUT...

Each round runs every engine once on every input, in the same order, so that a change of the machine's
speed during the run affects all engines alike. Engine time is the report's `seconds` (setup, iterations
and, for auto, the SGD phase). Writes DIR/speed.json (per input and engine: the times, their median, the
final chi2 of every run, and the first run's provenance and options) and DIR/summary.md.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile


def run_once(binary, engine, path, report):
    cmd = [binary, "solve", "--in", path, "--report", report] + engine.split()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(report) as f:
        return json.load(f)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--loopbench", required=True, help="the loopbench binary")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--runs", type=int, default=5, help="rounds (default 5)")
    p.add_argument("--engines", default="auto,gn,ceres --init file",
                   help="comma-separated engine arguments (default: auto,gn,ceres --init file)")
    p.add_argument("inputs", nargs="+", help="pose-graph files")
    a = p.parse_args()
    if a.runs < 1:
        sys.exit("solver_speed: --runs must be positive")
    engines = ["--engine " + e.strip() for e in a.engines.split(",") if e.strip()]
    os.makedirs(a.out, exist_ok=True)
    results = {path: {e: {"seconds": [], "final_chi2": []} for e in engines} for path in a.inputs}
    with tempfile.TemporaryDirectory() as tmp:
        report = os.path.join(tmp, "report.json")
        for r in range(a.runs):
            for path in a.inputs:
                for e in engines:
                    d = run_once(a.loopbench, e, path, report)
                    slot = results[path][e]
                    slot["seconds"].append(d["seconds"])
                    slot["final_chi2"].append(d["final_chi2"])
                    if r == 0:
                        slot["report"] = {k: v for k, v in d.items() if k != "summary"}
                    if sys.stderr.isatty():
                        print(f"round {r + 1}/{a.runs} {os.path.basename(path)} {e}: {d['seconds']:.3f} s",
                              file=sys.stderr)
    provenance = None
    for per_input in results.values():
        for slot in per_input.values():
            slot["median_seconds"] = statistics.median(slot["seconds"])
            provenance = provenance or dict(slot["report"]["provenance"])
    # The binary's build and machine (every run's own provenance, with its input's sha256, is kept too).
    for key in ("command_line", "input", "input_sha256", "seed", "date_utc", "load_average_1min"):
        provenance.pop(key, None)
    provenance["command_line"] = " ".join(sys.argv)
    with open(os.path.join(a.out, "speed.json"), "w") as f:
        json.dump({"provenance": provenance, "runs": a.runs, "engines": engines,
                   "load_average_at_end": os.getloadavg(), "inputs": results}, f, indent=1)
    with open(os.path.join(a.out, "summary.md"), "w") as f:
        f.write("| input | engine | median s | min s | max s | final chi2 (all runs) |\n|---|---|---|---|---|---|\n")
        for path, per_input in results.items():
            for e, s in per_input.items():
                chi = sorted(set(f"{c:.10g}" for c in s["final_chi2"]))
                f.write(f"| {os.path.basename(path)} | `{e}` | {s['median_seconds']:.3f} | "
                        f"{min(s['seconds']):.3f} | {max(s['seconds']):.3f} | {', '.join(chi)} |\n")


if __name__ == "__main__":
    main()
