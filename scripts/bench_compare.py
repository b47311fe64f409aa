#!/usr/bin/python3
"""The performance gate: perf_suite's deterministic counters against a stored baseline, and its time against
a base revision's perf_suite run interleaved with it in the same session.

  bench_compare.py BASELINE.json --head PERF_SUITE --base BASE_PERF_SUITE [--out DIR] [options]
  bench_compare.py BASELINE.json CONTENDER.json [--allow-missing]
  bench_compare.py --machine-label

Two kinds of check (README "Performance tracking"):

* Deterministic counters (state.counters: final chi2, iterations to a threshold, QR counts, allocations,
  ...) of the head's run are compared with the stored BASELINE (results/bench/<machine>/perf_suite.json): a
  change beyond the counter's tolerance fails. Integers are exact; floating-point values have a relative
  tolerance (TOLERANCES below). A counter that differs between repetitions is not deterministic: fails too.
* Time (cpu_time by default) is compared only between two binaries run here, interleaved: --rounds
  invocations of each, alternating which goes first (head, base, base, head, ...), each of --repetitions
  repetitions. A benchmark fails only when the median of the head's samples is at least 1 +
  --time-threshold (default 2x) that of the base, the one-sided Mann-Whitney U test (scipy) gives p <
  --alpha over at least --min-samples samples a side, and an interleaved rerun of just those benchmarks says
  the same. With --same-source (both built from one source tree) time never fails. With a CONTENDER file
  instead of --head/--base, time is printed for information only: a stored run is another session,
  possibly on a host of another speed, so its times are no reference.

Exit status: 0 pass (warnings allowed), 1 regression, 2 usage error or bad input (the file is named).
"""

import argparse
import fnmatch
import math
import os
import re
import statistics
import subprocess
import sys

from bench_runs import BadInput, Run, machine_label, this_machine_label  # noqa: F401 (machine_label: tests)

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
                report.fail("%s %s: differs between repetitions (%s ... %s): not deterministic"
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


def counters_moved_since_base(base_run, head_run, names, report):
    """Information for the reviewer: counters that differ between the base revision's run and the head's."""
    for name in names:
        old_c, new_c = base_run.counters(name), head_run.counters(name)
        for counter in sorted(set(old_c) & set(new_c)):
            old, new = old_c[counter][0], new_c[counter][0]
            if not within(tolerance(counter, old), old, new):
                report.info("%s %s: %s at the base revision, %s at the head" % (name, counter, fmt(old), fmt(new)))


def slowdown(base_run, head_run, name, args):
    """(median ratio head / base, one-sided p that the head is slower, samples base, head, medians)."""
    from scipy.stats import mannwhitneyu
    old_t, new_t = base_run.times(name, args.time_field), head_run.times(name, args.time_field)
    old_med, new_med = statistics.median(old_t), statistics.median(new_t)
    p = None
    if len(old_t) >= 2 and len(new_t) >= 2:
        p = float(mannwhitneyu(new_t, old_t, alternative="greater").pvalue)
    return new_med / old_med, p, len(old_t), len(new_t), old_med, new_med


def is_regression(ratio, p, n_old, n_new, args):
    return ratio >= 1 + args.time_threshold and p is not None and p < args.alpha and \
        min(n_old, n_new) >= args.min_samples


def describe_time(name, args, ratio, p, n_old, n_new, old_med, new_med):
    return "%s %s: base %s, head %s (x%.2f, p = %s, %d/%d samples)" % (
        name, args.time_field, fmt_time(old_med), fmt_time(new_med), ratio,
        "n/a" if p is None else "%.2g" % p, n_old, n_new)


def run_once(binary, path, args, names=None):
    command = [binary, "--benchmark_repetitions=%d" % args.repetitions, "--benchmark_min_time=%s" % args.min_time,
               "--benchmark_enable_random_interleaving=true", "--benchmark_out=" + path,
               "--benchmark_out_format=json"]
    pattern = "|".join(re.escape(n) for n in names) if names else args.filter
    if pattern:
        command.append("--benchmark_filter=^(%s)$" % pattern)
    command += ["--benchmark_context=%s" % c for c in args.context]
    try:
        done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    except OSError as e:
        raise BadInput("%s: cannot run: %s" % (binary, e.strerror))
    if done.returncode != 0:
        raise BadInput("%s: failed (exit %d): %s" % (binary, done.returncode, done.stderr.strip()[-2000:]))


def interleaved(args, tag, names=None):
    """Runs --head and --base alternately, --rounds each; returns (head Run, base Run)."""
    os.makedirs(args.out, exist_ok=True)
    files = {"head": [], "base": []}
    for k in range(args.rounds):
        for side in (("head", "base") if k % 2 == 0 else ("base", "head")):
            path = os.path.join(args.out, "%s_%s_%d.json" % (tag, side, k))
            run_once(args.head if side == "head" else args.base, path, args, names)
            files[side].append(path)
    return Run(files["head"]), Run(files["base"])


def check_times(head_run, base_run, names, args, report):
    suspects = []
    for name in names:
        measured = slowdown(base_run, head_run, name, args)
        text = describe_time(name, args, *measured)
        ratio, p = measured[0], measured[1]
        if is_regression(*measured[:4], args):
            suspects.append((name, text))
        elif ratio >= 1 + args.warn_threshold and p is not None and p < args.alpha:
            report.warn(text + ": slower, below the x%.2f failure threshold" % (1 + args.time_threshold))
        else:
            report.ok(text)
    if not suspects:
        return
    if args.same_source:
        for _, text in suspects:
            report.warn(text + ": head and base are built from the same source, so this is noise")
        return
    print("bench_compare: confirming %s with an interleaved rerun" % ", ".join(n for n, _ in suspects), flush=True)
    head_again, base_again = interleaved(args, "rerun", [n for n, _ in suspects])
    for name, text in suspects:
        if name not in head_again.rows or name not in base_again.rows:
            report.fail(text + "; the rerun did not produce it")
            continue
        again = slowdown(base_again, head_again, name, args)
        confirm = "rerun x%.2f (p = %s)" % (again[0], "n/a" if again[1] is None else "%.2g" % again[1])
        if is_regression(*again[:4], args):
            report.fail(text + "; confirmed by " + confirm)
        else:
            report.warn(text + "; not confirmed by " + confirm)


def benchmark_names(baseline, run, report, args):
    """Benchmarks of the baseline also in `run`; reports errors, missing and new ones."""
    for name, message in sorted(run.errors.items()):
        report.fail("%s: the benchmark reported an error: %s" % (name, message))
    for name in baseline.rows:
        if name not in run.rows and name not in run.errors:
            (report.info if args.allow_missing or args.filter else report.fail)(
                "%s: in the baseline but not in this run%s"
                % (name, "" if args.allow_missing or args.filter else " (removed or filtered out? --allow-missing)"))
    for name in run.rows:
        if name not in baseline.rows:
            report.warn("%s: not in the baseline (record a new one, README)" % name)
    return [n for n in baseline.rows if n in run.rows]


def describe_run(label, run):
    keys = ("git_sha", "build_type", "test_slowdown", "mode")
    return "%s %s (machine %s; %s)" % (label, run.path, run.label(),
                                      ", ".join("%s=%s" % (k, run.context.get(k, "?")) for k in keys))


def compare(args):
    baseline = Run([args.baseline])
    report = Report()
    print(describe_run("baseline: ", baseline))
    if args.head:
        head_run, base_run = interleaved(args, "gate")
        print(describe_run("head:     ", head_run))
        print(describe_run("base:     ", base_run))
    else:
        head_run, base_run = Run([args.contender]), None
        print(describe_run("contender:", head_run))
    names = benchmark_names(baseline, head_run, report, args)
    report.lines.append("counters (against the stored baseline, on every machine):")
    check_counters(baseline, head_run, names, report)
    if base_run is None:
        report.lines.append("time (%s): information only; time is gated only against a base build run "
                            "interleaved in the same session (--head/--base)" % args.time_field)
        for name in names:
            report.info(describe_time(name, args, *slowdown(baseline, head_run, name, args))
                        .replace("base ", "stored ", 1))
    else:
        timed = [n for n in head_run.rows if n in base_run.rows]
        counters_moved_since_base(base_run, head_run, timed, report)
        for name in head_run.rows:
            if name not in base_run.rows:
                report.info("%s: not in the base revision's suite, no time comparison" % name)
        report.lines.append("time (%s, head against base, %d x %d interleaved samples; fails at >= x%.2f, "
                            "p < %g, confirmed by a rerun%s):"
                            % (args.time_field, args.rounds, args.repetitions, 1 + args.time_threshold,
                               args.alpha, "; same source: never fails" if args.same_source else ""))
        check_times(head_run, base_run, timed, args, report)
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


def parse(argv):
    p = Parser(description=__doc__.split("\n\n")[0], epilog="Exit status: 0 pass (warnings allowed), "
               "1 regression, 2 usage error or bad input.")
    p.add_argument("baseline", nargs="?", help="the stored baseline JSON (results/bench/<machine>/...)")
    p.add_argument("contender", nargs="?", help="a run's JSON: counters only, time for information")
    p.add_argument("--machine-label", action="store_true", help="print this machine's label and exit")
    p.add_argument("--head", help="the perf_suite under test (run interleaved with --base)")
    p.add_argument("--base", help="the base revision's perf_suite")
    p.add_argument("--out", default="out/bench/gate", help="directory for the runs' JSON (default %(default)s)")
    p.add_argument("--rounds", type=int, default=5, help="invocations of each binary (default 5)")
    p.add_argument("--repetitions", type=int, default=2, help="repetitions per invocation (default 2)")
    p.add_argument("--min-time", default="0.02", help="--benchmark_min_time (default 0.02)")
    p.add_argument("--filter", help="regex of the benchmarks to run (others missing is then no failure)")
    p.add_argument("--context", action="append", default=[], help="KEY=VALUE for both runs' context")
    p.add_argument("--same-source", action="store_true", help="head and base come from one source: time "
                   "cannot fail")
    p.add_argument("--time-field", choices=["cpu_time", "real_time"], default="cpu_time")
    p.add_argument("--time-threshold", type=float, default=1.0,
                   help="median ratio head/base - 1 that can fail (default 1.0: x2)")
    p.add_argument("--warn-threshold", type=float, default=0.1,
                   help="significant slowdown reported as a warning (default 0.1: x1.1)")
    p.add_argument("--alpha", type=float, default=0.01, help="significance level (default 0.01)")
    p.add_argument("--min-samples", type=int, default=6,
                   help="samples needed on each side to fail on time (default 6)")
    p.add_argument("--allow-missing", action="store_true",
                   help="a baseline benchmark absent from the run is not a failure (filtered runs)")
    args = p.parse_args(argv)
    if args.machine_label:
        return args
    if not args.baseline:
        p.error("BASELINE is required")
    if bool(args.head) != bool(args.base) or bool(args.head) == bool(args.contender):
        p.error("give either CONTENDER.json or both --head and --base")
    if args.rounds < 1 or args.repetitions < 1 or args.min_samples < 2 or args.time_threshold <= 0 or \
            not 0 < args.alpha < 1:
        p.error("need --rounds, --repetitions >= 1, --min-samples >= 2, --time-threshold > 0, 0 < --alpha < 1")
    return args


def main(argv):
    args = parse(argv)
    if args.machine_label:
        print(this_machine_label())
        return 0
    try:
        return compare(args)
    except BadInput as e:
        print("bench_compare: error: %s" % e, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
