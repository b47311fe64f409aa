#!/usr/bin/python3
"""The performance gate: compares a Google Benchmark JSON run (the contender) with a stored baseline.

  bench_compare.py BASELINE.json CONTENDER.json [--binary PERF_SUITE] [options]
  bench_compare.py --machine-label

Two kinds of check (README "Performance tracking"):

* Deterministic counters (state.counters: final chi2, iterations to a threshold, QR counts, allocations,
  ...) are gated on every machine: a change beyond the counter's tolerance fails. Integers are exact;
  floating-point values have a relative tolerance (TOLERANCES below). A counter that differs between the
  repetitions of one run is not deterministic, which fails too.
* Time (cpu_time by default: a shared machine does not charge it while the benchmark is descheduled) is a
  warning, except when all of these hold: the two runs come from the same machine label (CPU model and
  core count), both are Release builds, the median slowdown is at least --time-threshold (+100 %), the
  Mann-Whitney U test (one-sided, scipy) gives p < --alpha over at least --repetitions (9) repetitions on
  each side, and a rerun of just those benchmarks (--binary) shows the same. Without --binary a time
  regression stays a warning ("not confirmed").

Exit status: 0 pass (warnings allowed), 1 regression, 2 usage error or bad input (the file is named).
"""

import argparse
import fnmatch
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile

# Per-counter tolerance, first matching pattern wins: ("exact",) or ("relative", r) meaning
# |new - old| <= r * max(|old|, 1e-300). Unlisted counters: exact when the baseline value is an integer,
# else relative 1e-6.
TOLERANCES = [
    # chi2 after floating-point work: bit-identical with one binary, but libm picks CPU-specific code
    # paths (FMA or not) on another machine, so a few ulps may grow over the iterations.
    ("*chi2*", ("relative", 1e-6)),
    # llvmpipe rasterises with the CPU's vector width: edge pixels may differ across machines.
    ("ink_pixels", ("relative", 0.02)),
    # Memory: a field added to a struct (8 bytes on a ~430-byte treemap node is +1.8 %) is no regression;
    # and the peak, counted in usable block sizes, moves by a few bytes between identical runs as glibc's
    # mmap threshold moves (bench/alloc_counter.cc). A zero baseline (BM_Chi2's alloc_count) stays exact.
    ("alloc_*", ("relative", 0.05)),
    ("memory_bytes", ("relative", 0.05)),
]
DEFAULT_FLOAT_TOLERANCE = ("relative", 1e-6)

# Keys of a benchmark row that are not user counters.
STANDARD_KEYS = {
    "name", "family_index", "per_family_instance_index", "run_name", "run_type", "repetitions",
    "repetition_index", "threads", "iterations", "real_time", "cpu_time", "time_unit", "aggregate_name",
    "aggregate_unit", "error_occurred", "error_message", "bytes_per_second", "items_per_second", "label",
    "allocs_per_iter", "max_bytes_used",
}
NS_PER_UNIT = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}


class BadInput(Exception):
    pass


def slug(text):
    text = re.sub(r"\((r|tm)\)", "", text.lower())
    return re.sub(r"[^a-z0-9]+", "-", text).strip("-") or "unknown"


def machine_label(cpu_model, cores):
    """'AMD EPYC' with 2 cores -> 'amd-epyc-2cpu'."""
    return "%s-%scpu" % (slug(cpu_model), cores)


def this_machine_label():
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return machine_label(model, len(os.sched_getaffinity(0)))


class Run:
    """One benchmark JSON: its context and, per benchmark, the rows of its repetitions."""

    def __init__(self, path):
        self.path = path
        try:
            with open(path) as f:
                data = json.load(f)
        except OSError as e:
            raise BadInput("%s: cannot read: %s" % (path, e.strerror))
        except ValueError as e:
            raise BadInput("%s: not valid JSON: %s" % (path, e))
        if not isinstance(data, dict) or not isinstance(data.get("benchmarks"), list) or \
                not isinstance(data.get("context"), dict):
            raise BadInput("%s: not a Google Benchmark JSON (needs 'context' and 'benchmarks')" % path)
        self.context = data["context"]
        self.rows = {}  # run name -> rows, in file order
        self.errors = {}
        for row in data["benchmarks"]:
            if not isinstance(row, dict) or "name" not in row:
                raise BadInput("%s: a benchmark entry has no name" % path)
            if row.get("run_type", "iteration") != "iteration":
                continue  # aggregates (mean, median, ...) are recomputed from the repetitions
            name = row.get("run_name", row["name"])
            if row.get("error_occurred"):
                self.errors[name] = row.get("error_message", "error")
                continue
            for key in ("real_time", "cpu_time", "time_unit"):
                if key not in row:
                    raise BadInput("%s: benchmark %s has no %s" % (path, name, key))
            if row["time_unit"] not in NS_PER_UNIT:
                raise BadInput("%s: benchmark %s has unknown time_unit %r" % (path, name, row["time_unit"]))
            self.rows.setdefault(name, []).append(row)

    def label(self):
        if "cpu_model" in self.context and "cores" in self.context:
            return machine_label(self.context["cpu_model"], self.context["cores"])
        return None

    def times(self, name, field):
        return [r[field] * NS_PER_UNIT[r["time_unit"]] for r in self.rows.get(name, [])]

    def counters(self, name):
        """{counter: [value per repetition]}."""
        out = {}
        for row in self.rows.get(name, []):
            for key, value in row.items():
                if key not in STANDARD_KEYS and isinstance(value, (int, float)) and not isinstance(value, bool):
                    out.setdefault(key, []).append(float(value))
        return out


def tolerance(counter, baseline_value):
    for pattern, rule in TOLERANCES:
        if fnmatch.fnmatchcase(counter, pattern):
            return rule
    if float(baseline_value).is_integer():
        return ("exact",)
    return DEFAULT_FLOAT_TOLERANCE


def within(rule, old, new):
    if rule[0] == "exact":
        return old == new
    return abs(new - old) <= rule[1] * max(abs(old), 1e-300)


def describe(rule):
    return "exact" if rule[0] == "exact" else "rel %g" % rule[1]


def fmt(value):
    return ("%d" % value) if float(value).is_integer() and abs(value) < 1e15 else ("%.10g" % value)


def fmt_time(ns):
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("us", 1e3)):
        if ns >= scale:
            return "%.3g %s" % (ns / scale, unit)
    return "%.3g ns" % ns


class Report:
    def __init__(self):
        self.failures, self.warnings, self.lines = [], [], []

    def fail(self, text):
        self.failures.append(text)
        self.lines.append("  FAIL  " + text)

    def warn(self, text):
        self.warnings.append(text)
        self.lines.append("  warn  " + text)

    def info(self, text):
        self.lines.append("  info  " + text)

    def ok(self, text):
        self.lines.append("  ok    " + text)


def check_counters(base, new, names, report):
    for name in names:
        old_c, new_c = base.counters(name), new.counters(name)
        for counter, values in sorted(new_c.items()):
            rule = tolerance(counter, values[0])
            if any(not within(rule, values[0], v) for v in values):
                report.fail("%s %s: differs between repetitions of one run (%s ... %s): not deterministic"
                            % (name, counter, fmt(min(values)), fmt(max(values))))
        changed = []
        for counter, old_values in sorted(old_c.items()):
            old = old_values[0]
            if counter not in new_c:
                report.fail("%s %s: missing (baseline %s)" % (name, counter, fmt(old)))
                continue
            value = new_c[counter][0]
            rule = tolerance(counter, old)
            if not within(rule, old, value):
                rel = (value - old) / abs(old) if old else math.inf
                report.fail("%s %s: %s -> %s (%+.3g%%, tolerance %s)"
                            % (name, counter, fmt(old), fmt(value), 100 * rel, describe(rule)))
                changed.append(counter)
        for counter in sorted(set(new_c) - set(old_c)):
            report.warn("%s %s: new counter (%s), not in the baseline" % (name, counter, fmt(new_c[counter][0])))
        if not changed and old_c:
            report.ok("%s: %d counters as in the baseline" % (name, len(old_c)))


def time_change(base, new, name, args):
    """(relative median change, one-sided p that new is slower or None, repetitions old, new)."""
    from scipy.stats import mannwhitneyu
    old_t, new_t = base.times(name, args.time_field), new.times(name, args.time_field)
    change = statistics.median(new_t) / statistics.median(old_t) - 1.0
    p = None
    if len(old_t) >= 2 and len(new_t) >= 2:
        p = float(mannwhitneyu(new_t, old_t, alternative="greater").pvalue)
    return change, p, len(old_t), len(new_t), statistics.median(old_t), statistics.median(new_t)


def is_regression(change, p, n_old, n_new, args):
    return change >= args.time_threshold and p is not None and p < args.alpha and \
        min(n_old, n_new) >= args.repetitions


def why_time_is_informational(base, new):
    """A reason string when timings of the two runs cannot gate, else None."""
    if base.label() is None or new.label() is None:
        return "a run does not record cpu_model and cores, so the machines cannot be matched"
    if base.label() != new.label():
        return "baseline machine %s, this run's machine %s" % (base.label(), new.label())
    for run in (base, new):
        if run.context.get("build_type") != "Release":
            return "%s is a %s build, not Release" % (run.path, run.context.get("build_type", "unlabelled"))
    return None


def rerun(binary, names, new, args):
    """Runs just `names` again with the contender's settings; returns the new Run."""
    min_time = new.context.get("min_time", args.rerun_min_time)
    out = tempfile.NamedTemporaryFile(prefix="bench_rerun_", suffix=".json", delete=False)
    out.close()
    command = [binary, "--benchmark_filter=^(%s)$" % "|".join(re.escape(n) for n in names),
               "--benchmark_repetitions=%d" % args.repetitions, "--benchmark_min_time=%s" % min_time,
               "--benchmark_enable_random_interleaving=true", "--benchmark_out=" + out.name,
               "--benchmark_out_format=json"]
    print("bench_compare: rerunning %s" % " ".join(command), flush=True)
    try:
        done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if done.returncode != 0:
            raise BadInput("%s: rerun failed (exit %d): %s" % (binary, done.returncode, done.stderr.strip()))
        return Run(out.name)
    except OSError as e:
        raise BadInput("%s: rerun failed: %s" % (binary, e))
    finally:
        os.unlink(out.name)


def check_times(base, new, names, args, report):
    reason = why_time_is_informational(base, new)
    if reason:
        report.info("time is informational only: " + reason)
    suspects = []
    for name in names:
        change, p, n_old, n_new, old_med, new_med = time_change(base, new, name, args)
        text = "%s %s: %s -> %s (%+.0f%%, p = %s, %d/%d repetitions)" % (
            name, args.time_field, fmt_time(old_med), fmt_time(new_med), 100 * change,
            "n/a" if p is None else "%.2g" % p, n_old, n_new)
        if reason:
            report.info(text)
        elif is_regression(change, p, n_old, n_new, args):
            suspects.append((name, text))
        elif change >= args.time_threshold:
            report.warn(text + ": slower, but not significant (needs p < %g over >= %d repetitions)"
                        % (args.alpha, args.repetitions))
        elif change >= args.warn_threshold and p is not None and p < args.alpha:
            report.warn(text + ": slower, below the +%.0f%% failure threshold" % (100 * args.time_threshold))
        else:
            report.ok(text)
    if not suspects:
        return
    if not args.binary:
        for _, text in suspects:
            report.warn(text + ": not confirmed (no --binary to rerun)")
        return
    again = rerun(args.binary, [n for n, _ in suspects], new, args)
    for name, text in suspects:
        if name not in again.rows:
            report.fail(text + "; the rerun did not produce it")
            continue
        change, p, n_old, n_new, _, new_med = time_change(base, again, name, args)
        confirm = "rerun %s (%+.0f%%, p = %s)" % (fmt_time(new_med), 100 * change,
                                                  "n/a" if p is None else "%.2g" % p)
        if is_regression(change, p, n_old, n_new, args):
            report.fail(text + "; confirmed by " + confirm)
        else:
            report.warn(text + "; not confirmed by " + confirm)


def compare(args):
    base, new = Run(args.baseline), Run(args.contender)
    report = Report()
    ctx = lambda run: ", ".join("%s=%s" % (k, run.context.get(k, "?"))
                                for k in ("git_sha", "build_type", "test_slowdown", "mode"))
    print("baseline:  %s (machine %s; %s)" % (base.path, base.label(), ctx(base)))
    print("contender: %s (machine %s; %s)" % (new.path, new.label(), ctx(new)))
    for name, message in sorted(new.errors.items()):
        report.fail("%s: the benchmark reported an error: %s" % (name, message))
    names = [n for n in base.rows if n in new.rows]
    for name in base.rows:
        if name not in new.rows and name not in new.errors:
            (report.info if args.allow_missing else report.fail)(
                "%s: in the baseline but not in this run%s"
                % (name, "" if args.allow_missing else " (removed or filtered out? --allow-missing)"))
    for name in new.rows:
        if name not in base.rows:
            report.warn("%s: not in the baseline (record a new one, README)" % name)
    report.lines.append("counters (gated on every machine):")
    check_counters(base, new, names, report)
    report.lines.append("time (%s; fails only at >= +%.0f%%, p < %g, >= %d repetitions, confirmed by a rerun):"
                        % (args.time_field, 100 * args.time_threshold, args.alpha, args.repetitions))
    check_times(base, new, names, args, report)
    print("\n".join(report.lines))
    if report.failures:
        print("bench_compare: FAIL: %d regression(s), %d warning(s)" % (len(report.failures), len(report.warnings)))
        return 1
    print("bench_compare: PASS: %d benchmarks, %d warning(s)" % (len(names), len(report.warnings)))
    return 0


class Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        print("bench_compare: error: " + message, file=sys.stderr)
        sys.exit(2)


def main(argv):
    p = Parser(description=__doc__.split("\n\n")[0], epilog="Exit status: 0 pass (warnings allowed), "
               "1 regression, 2 usage error or bad input.")
    p.add_argument("baseline", nargs="?", help="the stored baseline JSON (results/bench/<machine>/...)")
    p.add_argument("contender", nargs="?", help="the JSON of the run to check")
    p.add_argument("--machine-label", action="store_true", help="print this machine's label and exit")
    p.add_argument("--binary", help="the benchmark executable, to rerun suspected time regressions")
    p.add_argument("--time-field", choices=["cpu_time", "real_time"], default="cpu_time")
    p.add_argument("--time-threshold", type=float, default=1.0,
                   help="relative median slowdown that can fail (default 1.0 = +100%%)")
    p.add_argument("--warn-threshold", type=float, default=0.1,
                   help="significant slowdown reported as a warning (default 0.1 = +10%%)")
    p.add_argument("--alpha", type=float, default=0.05, help="significance level (default 0.05)")
    p.add_argument("--repetitions", type=int, default=9,
                   help="repetitions needed on each side to fail on time, and run by the rerun (default 9)")
    p.add_argument("--rerun-min-time", default="0.05",
                   help="--benchmark_min_time for the rerun when the contender's context has no min_time")
    p.add_argument("--allow-missing", action="store_true",
                   help="a baseline benchmark absent from the contender is not a failure (filtered runs)")
    args = p.parse_args(argv)
    if args.machine_label:
        print(this_machine_label())
        return 0
    if not args.baseline or not args.contender:
        p.error("BASELINE and CONTENDER are required")
    if args.repetitions < 2 or args.time_threshold <= 0 or not 0 < args.alpha < 1:
        p.error("need --repetitions >= 2, --time-threshold > 0 and 0 < --alpha < 1")
    try:
        return compare(args)
    except BadInput as e:
        print("bench_compare: error: %s" % e, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
