#!/usr/bin/python3
"""Tests of scripts/bench_compare.py (the performance gate) on hand-made Google Benchmark JSON files and on
stand-in perf_suite executables whose times and counters are set by each test.

Run by ctest (tests/CMakeLists.txt) with Debian's /usr/bin/python3 and python3-scipy (scripts/setup.sh).
"""

import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
TOOL = os.path.join(HERE, "..", "scripts", "bench_compare.py")
sys.path.insert(0, os.path.join(HERE, "..", "scripts"))
import bench_compare  # noqa: E402

BASE_TIMES = [10.0, 10.2, 9.9, 10.1, 10.0, 10.3, 9.8, 10.1, 10.0]  # ms, 9 repetitions
COUNTERS = {"final_chi2": 2612.123456789, "iterations_to_threshold": 17.0, "qr_count": 3000.0}
SGD = "BM_Sgd/iterations:50"

# A stand-in perf_suite: reads ITSELF.json ({"benchmarks": {name: [ms, counters]}, "factor", "slow_calls",
# "jitter", "log"}), writes one row per repetition of every benchmark the filter matches. Its times are ms
# x factor for the first slow_calls invocations (all when null), then x 1, each times (1 + jitter x
# uniform(-1, 1)). Every invocation appends its name to the shared log.
FAKE_SUITE = textwrap.dedent("""\
    #!/usr/bin/python3
    import json, os, random, re, sys
    config = json.load(open(sys.argv[0] + ".json"))
    args = dict(a.split("=", 1) for a in sys.argv[1:])
    with open(config["log"], "a") as log:
        log.write(os.path.basename(sys.argv[0]) + "\\n")
    calls = sum(1 for line in open(config["log"]) if line.strip() == os.path.basename(sys.argv[0])) - 1
    slow = config["slow_calls"] is None or calls < config["slow_calls"]
    pattern = args.get("--benchmark_filter", ".*")
    rows = []
    for name, (ms, counters) in config["benchmarks"].items():
        if not re.search(pattern, name):
            continue
        for rep in range(int(args["--benchmark_repetitions"])):
            noise = random.Random("%d/%d/%s" % (calls, rep, sys.argv[0])).uniform(-1, 1)
            t = ms * (config["factor"] if slow else 1.0) * (1 + config["jitter"] * noise)
            rows.append(dict({"name": name, "run_name": name, "run_type": "iteration", "real_time": t,
                              "cpu_time": t, "time_unit": "ms", "repetition_index": rep}, **counters))
    json.dump({"context": {"cpu_model": "AMD EPYC", "cores": "2", "build_type": "Release",
                           "git_sha": "abc", "test_slowdown": "OFF"}, "benchmarks": rows},
              open(args["--benchmark_out"], "w"))
    """)


def rows(name, times, counters):
    return [dict({"name": name, "run_name": name, "run_type": "iteration", "repetitions": len(times),
                  "repetition_index": i, "threads": 1, "iterations": 10, "real_time": t, "cpu_time": t,
                  "time_unit": "ms"}, **counters) for i, t in enumerate(times)]


def document(benchmarks, cpu="AMD EPYC", cores="2", build_type="Release"):
    """benchmarks: {name: (times, counters)}."""
    out = []
    for name, (times, counters) in benchmarks.items():
        out += rows(name, times, counters)
        out.append({"name": name + "_median", "run_name": name, "run_type": "aggregate",
                    "aggregate_name": "median", "real_time": 1.0, "cpu_time": 1.0, "time_unit": "ms"})
    return {"context": {"cpu_model": cpu, "cores": cores, "build_type": build_type, "git_sha": "abc",
                        "test_slowdown": "OFF", "min_time": "0.01"},
            "benchmarks": out}


class GateTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.addCleanup(self.dir.cleanup)
        self.log = os.path.join(self.dir.name, "calls.log")

    def write(self, name, doc):
        path = os.path.join(self.dir.name, name)
        with open(path, "w") as f:
            f.write(doc if isinstance(doc, str) else json.dumps(doc))
        return path

    def suite(self, name, factor=1.0, slow_calls=None, jitter=0.0, counters=COUNTERS, benchmarks=(SGD,)):
        path = os.path.join(self.dir.name, name)
        with open(path, "w") as f:
            f.write(FAKE_SUITE)
        os.chmod(path, 0o755)
        self.write(name + ".json", {"benchmarks": {b: [10.0, counters] for b in benchmarks}, "factor": factor,
                                    "slow_calls": slow_calls, "jitter": jitter, "log": self.log})
        return path

    def gate(self, *argv):
        """(exit status, output) of the gate, run in this process (scipy is imported once)."""
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            try:
                code = bench_compare.main(list(argv))
            except SystemExit as e:
                code = e.code
        return code, out.getvalue()

    def baseline(self, counters=COUNTERS, names=(SGD,)):
        return self.write("baseline.json", document({n: (BASE_TIMES, counters) for n in names}))

    def interleaved(self, head, base, *extra, baseline=None):
        return self.gate(baseline or self.baseline(), "--head", head, "--base", base,
                         "--out", os.path.join(self.dir.name, "out"), *extra)

    def pair(self, new_times=BASE_TIMES, new_counters=COUNTERS, **new_context):
        base = self.write("base.json", document({SGD: (BASE_TIMES, COUNTERS)}))
        return base, self.write("new.json", document({SGD: (new_times, new_counters)}, **new_context))

    def pair_with(self, base_counters, new_counters):
        base = self.write("base.json", document({"BM_X": (BASE_TIMES, base_counters)}))
        return base, self.write("new.json", document({"BM_X": (BASE_TIMES, new_counters)}))

    # Counters against the stored baseline.

    def test_identical_runs_pass(self):
        code, out = self.gate(*self.pair())
        self.assertEqual(code, 0, out)
        self.assertIn("bench_compare: PASS", out)
        self.assertIn("3 counters as in the baseline", out)

    def test_integer_counter_change_fails_naming_the_counter(self):
        code, out = self.gate(*self.pair(new_counters=dict(COUNTERS, qr_count=3001.0)))
        self.assertEqual(code, 1, out)
        self.assertIn("BM_Sgd/iterations:50 qr_count: 3000 -> 3001", out)
        self.assertIn("tolerance exact", out)

    def test_floating_counter_has_a_relative_tolerance(self):
        inside = dict(COUNTERS, final_chi2=COUNTERS["final_chi2"] * (1 + 1e-8))
        self.assertEqual(self.gate(*self.pair(new_counters=inside))[0], 0)
        outside = dict(COUNTERS, final_chi2=COUNTERS["final_chi2"] * (1 + 1e-4))
        code, out = self.gate(*self.pair(new_counters=outside))
        self.assertEqual(code, 1, out)
        self.assertIn("final_chi2", out)
        self.assertIn("tolerance rel 1e-06", out)

    def test_memory_counters_tolerate_five_percent_but_not_from_zero(self):
        base = dict(COUNTERS, memory_bytes=100000.0, alloc_count=0.0)
        self.assertEqual(self.gate(*self.pair_with(base, dict(base, memory_bytes=104000.0)))[0], 0)
        code, out = self.gate(*self.pair_with(base, dict(base, memory_bytes=106000.0)))
        self.assertEqual(code, 1, out)
        self.assertIn("memory_bytes: 100000 -> 106000 (+6%, tolerance rel 0.05)", out)
        code, out = self.gate(*self.pair_with(base, dict(base, alloc_count=1.0)))
        self.assertEqual(code, 1, out)
        self.assertIn("alloc_count: 0 -> 1", out)

    def test_missing_counter_fails_and_new_counter_warns(self):
        changed = {k: v for k, v in COUNTERS.items() if k != "qr_count"}
        changed["height"] = 12.0
        code, out = self.gate(*self.pair(new_counters=changed))
        self.assertEqual(code, 1, out)
        self.assertIn("qr_count: missing", out)
        self.assertIn("height: new counter", out)

    def test_counter_differing_between_repetitions_is_not_deterministic(self):
        base = self.write("base.json", document({"BM_X": (BASE_TIMES, COUNTERS)}))
        doc = document({"BM_X": (BASE_TIMES, COUNTERS)})
        doc["benchmarks"][3]["iterations_to_threshold"] = 18.0
        code, out = self.gate(base, self.write("new.json", doc))
        self.assertEqual(code, 1, out)
        self.assertIn("not deterministic", out)

    def test_a_stored_run_never_fails_on_time_but_still_gates_counters(self):
        code, out = self.gate(*self.pair(new_times=[t * 3 for t in BASE_TIMES], cpu="Other CPU"))
        self.assertEqual(code, 0, out)
        self.assertIn("time (cpu_time): information only", out)
        self.assertIn("info  BM_Sgd/iterations:50 cpu_time: stored 10 ms, head 30 ms (x3.00", out)
        self.assertEqual(self.gate(*self.pair(new_counters=dict(COUNTERS, qr_count=1.0)))[0], 1)

    def test_missing_benchmark_fails_unless_allowed(self):
        base = self.write("base.json", document({"BM_A": (BASE_TIMES, COUNTERS), "BM_B": (BASE_TIMES, COUNTERS)}))
        new = self.write("new.json", document({"BM_A": (BASE_TIMES, COUNTERS)}))
        code, out = self.gate(base, new)
        self.assertEqual(code, 1, out)
        self.assertIn("BM_B: in the baseline but not in this run", out)
        self.assertEqual(self.gate(base, new, "--allow-missing")[0], 0)

    def test_benchmark_error_fails(self):
        base, _ = self.pair()
        doc = document({})
        doc["benchmarks"].append({"name": SGD, "run_name": SGD, "run_type": "iteration", "error_occurred": True,
                                  "error_message": "boom"})
        code, out = self.gate(base, self.write("new.json", doc))
        self.assertEqual(code, 1, out)
        self.assertIn("reported an error: boom", out)

    # Time: head against base, interleaved.

    def test_the_two_binaries_run_alternately(self):
        code, out = self.interleaved(self.suite("head"), self.suite("base"), "--rounds", "4")
        self.assertEqual(code, 0, out)
        with open(self.log) as f:
            self.assertEqual(f.read().split(), ["head", "base", "base", "head", "head", "base", "base", "head"])

    def test_the_same_binary_against_itself_passes(self):
        suite = self.suite("suite", jitter=0.3)
        code, out = self.interleaved(suite, suite)
        self.assertEqual(code, 0, out)
        self.assertIn("ok    BM_Sgd/iterations:50 cpu_time: base", out)
        self.assertIn("5 x 2 interleaved samples", out)
        self.assertIn("bench_compare: PASS", out)

    def test_noise_of_forty_percent_does_not_fail(self):
        code, out = self.interleaved(self.suite("head", jitter=0.4), self.suite("base", jitter=0.4))
        self.assertEqual(code, 0, out)
        self.assertNotIn("FAIL", out)

    def test_confirmed_slowdown_fails(self):
        code, out = self.interleaved(self.suite("head", factor=2.5), self.suite("base"))
        self.assertEqual(code, 1, out)
        self.assertIn("FAIL  BM_Sgd/iterations:50 cpu_time: base 10 ms, head 25 ms (x2.50", out)
        self.assertIn("confirmed by rerun x2.50", out)
        with open(self.log) as f:
            self.assertEqual(len(f.read().split()), 20)  # 5 rounds each, and 5 more each for the rerun

    def test_slowdown_that_does_not_persist_on_rerun_only_warns(self):
        code, out = self.interleaved(self.suite("head", factor=2.5, slow_calls=5), self.suite("base"))
        self.assertEqual(code, 0, out)
        self.assertIn("not confirmed by rerun x1.00", out)

    def test_slowdown_below_the_threshold_only_warns(self):
        code, out = self.interleaved(self.suite("head", factor=1.8), self.suite("base"))
        self.assertEqual(code, 0, out)
        self.assertIn("slower, below the x2.00 failure threshold", out)

    def test_too_few_samples_cannot_fail_on_time(self):
        code, out = self.interleaved(self.suite("head", factor=3.0), self.suite("base"), "--rounds", "2")
        self.assertEqual(code, 0, out)
        self.assertIn("4/4 samples", out)

    def test_same_source_never_fails_on_time(self):
        code, out = self.interleaved(self.suite("head", factor=3.0), self.suite("base"), "--same-source")
        self.assertEqual(code, 0, out)
        self.assertIn("built from the same source, so this is noise", out)

    def test_interleaved_counters_are_checked_against_the_stored_baseline(self):
        head = self.suite("head", counters=dict(COUNTERS, qr_count=3001.0))
        code, out = self.interleaved(head, self.suite("base"))
        self.assertEqual(code, 1, out)
        self.assertIn("FAIL  BM_Sgd/iterations:50 qr_count: 3000 -> 3001", out)
        self.assertIn("info  BM_Sgd/iterations:50 qr_count: 3000 at the base revision, 3001 at the head", out)

    def test_a_benchmark_new_in_the_head_has_no_time_comparison(self):
        head = self.suite("head", benchmarks=(SGD, "BM_New"))
        code, out = self.interleaved(head, self.suite("base"))
        self.assertEqual(code, 0, out)
        self.assertIn("BM_New: not in the base revision's suite, no time comparison", out)

    def test_a_failing_binary_is_bad_input(self):
        broken = self.write("broken", "#!/bin/sh\necho crashed >&2\nexit 3\n")
        os.chmod(broken, 0o755)
        code, out = self.interleaved(self.suite("head"), broken)
        self.assertEqual(code, 2, out)
        self.assertIn("broken: failed (exit 3): crashed", out)

    # Usage and bad input.

    def test_bad_input_exits_2_naming_the_file(self):
        base, _ = self.pair()
        missing = os.path.join(self.dir.name, "nope.json")
        result = subprocess.run([sys.executable, TOOL, base, missing], capture_output=True, text=True)
        self.assertEqual(result.returncode, 2)
        self.assertIn("nope.json: cannot read", result.stderr)
        code, out = self.gate(self.write("broken.json", "{\"context\": {"), base)
        self.assertEqual(code, 2, out)
        self.assertIn("broken.json: not valid JSON", out)
        code, out = self.gate(base, self.write("other.json", {"hello": 1}))
        self.assertEqual(code, 2, out)
        self.assertIn("other.json: not a Google Benchmark JSON", out)

    def test_usage(self):
        result = subprocess.run([sys.executable, TOOL, "--help"], capture_output=True, text=True)
        self.assertEqual(result.returncode, 0)
        self.assertIn("Exit status", result.stdout)
        for argv in ([], ["--bogus"], ["b.json"], ["b.json", "c.json", "--head", "h", "--base", "b"],
                     ["b.json", "--head", "h"]):
            self.assertEqual(subprocess.run([sys.executable, TOOL] + argv, capture_output=True).returncode, 2, argv)

    def test_machine_label(self):
        self.assertEqual(bench_compare.machine_label("AMD EPYC", 2), "amd-epyc-2cpu")
        self.assertEqual(bench_compare.machine_label("Intel(R) Core(TM) i7-8700 CPU @ 3.20GHz", "12"),
                         "intel-core-i7-8700-cpu-3-20ghz-12cpu")
        label = subprocess.run([sys.executable, TOOL, "--machine-label"], capture_output=True, text=True)
        self.assertEqual(label.returncode, 0)
        self.assertRegex(label.stdout.strip(), r"^[a-z0-9-]+-\d+cpu$")


if __name__ == "__main__":
    unittest.main(verbosity=2)
