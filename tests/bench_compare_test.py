#!/usr/bin/python3
"""Tests of scripts/bench_compare.py (the performance gate) on hand-made Google Benchmark JSON files.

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
SLOW_TIMES = [t * 2.5 for t in BASE_TIMES]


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


COUNTERS = {"final_chi2": 2612.123456789, "iterations_to_threshold": 17.0, "qr_count": 3000.0}


class GateTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.addCleanup(self.dir.cleanup)

    def write(self, name, doc):
        path = os.path.join(self.dir.name, name)
        with open(path, "w") as f:
            f.write(doc if isinstance(doc, str) else json.dumps(doc))
        return path

    def fake_binary(self, times):
        """An executable that writes a run of every filtered benchmark with `times`, as perf_suite would."""
        path = os.path.join(self.dir.name, "fake_suite")
        with open(path, "w") as f:
            f.write(textwrap.dedent("""\
                #!/usr/bin/python3
                import json, re, sys
                args = dict(a.split("=", 1) for a in sys.argv[1:])
                names = re.match(r"\\^\\((.*)\\)\\$$", args["--benchmark_filter"]).group(1).split("|")
                rows = []
                for n in names:
                    n = re.sub(r"\\\\(.)", r"\\1", n)
                    rows += [{"name": n, "run_name": n, "run_type": "iteration", "real_time": t,
                              "cpu_time": t, "time_unit": "ms", "final_chi2": %r} for t in %r]
                json.dump({"context": {"cpu_model": "AMD EPYC", "cores": "2", "build_type": "Release"},
                           "benchmarks": rows}, open(args["--benchmark_out"], "w"))
                """ % (COUNTERS["final_chi2"], times)))
        os.chmod(path, 0o755)
        return path

    def gate(self, base, new, *extra):
        """(exit status, output) of the gate, run in this process (scipy is imported once)."""
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            try:
                code = bench_compare.main([base, new] + list(extra))
            except SystemExit as e:
                code = e.code
        return code, out.getvalue()

    def pair(self, new_times=BASE_TIMES, new_counters=COUNTERS, **new_context):
        base = self.write("base.json", document({"BM_Sgd/iterations:50": (BASE_TIMES, COUNTERS)}))
        new = self.write("new.json", document({"BM_Sgd/iterations:50": (new_times, new_counters)}, **new_context))
        return base, new

    def pair_with(self, base_counters, new_counters):
        base = self.write("base.json", document({"BM_X": (BASE_TIMES, base_counters)}))
        return base, self.write("new.json", document({"BM_X": (BASE_TIMES, new_counters)}))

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

    def test_confirmed_slowdown_fails(self):
        base, new = self.pair(new_times=SLOW_TIMES)
        code, out = self.gate(base, new, "--binary", self.fake_binary(SLOW_TIMES))
        self.assertEqual(code, 1, out)
        self.assertIn("+150%", out)
        self.assertIn("confirmed by rerun", out)

    def test_slowdown_that_does_not_persist_on_rerun_only_warns(self):
        base, new = self.pair(new_times=SLOW_TIMES)
        code, out = self.gate(base, new, "--binary", self.fake_binary(BASE_TIMES))
        self.assertEqual(code, 0, out)
        self.assertIn("not confirmed by rerun", out)

    def test_slowdown_without_a_binary_to_rerun_only_warns(self):
        code, out = self.gate(*self.pair(new_times=SLOW_TIMES))
        self.assertEqual(code, 0, out)
        self.assertIn("not confirmed (no --binary to rerun)", out)

    def test_slowdown_below_the_threshold_only_warns(self):
        base, new = self.pair(new_times=[t * 1.5 for t in BASE_TIMES])
        code, out = self.gate(base, new, "--binary", self.fake_binary(SLOW_TIMES))
        self.assertEqual(code, 0, out)
        self.assertIn("below the +100% failure threshold", out)

    def test_too_few_repetitions_cannot_fail_on_time(self):
        base, new = self.pair(new_times=SLOW_TIMES[:3])
        code, out = self.gate(base, new, "--binary", self.fake_binary(SLOW_TIMES))
        self.assertEqual(code, 0, out)
        self.assertIn("not significant (needs p < 0.05 over >= 9 repetitions)", out)

    def test_other_machine_makes_time_informational_but_still_gates_counters(self):
        base, new = self.pair(new_times=SLOW_TIMES, cpu="Intel(R) Xeon(R) CPU E5-2680 v4 @ 2.40GHz")
        code, out = self.gate(base, new, "--binary", self.fake_binary(SLOW_TIMES))
        self.assertEqual(code, 0, out)
        self.assertIn("time is informational only: baseline machine amd-epyc-2cpu, this run's machine "
                      "intel-xeon-cpu-e5-2680-v4-2-40ghz-2cpu", out)
        base, new = self.pair(new_counters=dict(COUNTERS, qr_count=1.0), cpu="Other CPU")
        self.assertEqual(self.gate(base, new)[0], 1)

    def test_debug_build_makes_time_informational(self):
        base, new = self.pair(new_times=SLOW_TIMES, build_type="Debug")
        code, out = self.gate(base, new, "--binary", self.fake_binary(SLOW_TIMES))
        self.assertEqual(code, 0, out)
        self.assertIn("is a Debug build, not Release", out)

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
        doc["benchmarks"].append({"name": "BM_Sgd/iterations:50", "run_name": "BM_Sgd/iterations:50",
                                  "run_type": "iteration", "error_occurred": True, "error_message": "boom"})
        code, out = self.gate(base, self.write("new.json", doc))
        self.assertEqual(code, 1, out)
        self.assertIn("reported an error: boom", out)

    def test_bad_input_exits_2_naming_the_file(self):
        base, _ = self.pair()
        missing = os.path.join(self.dir.name, "nope.json")
        result = subprocess.run([sys.executable, TOOL, base, missing], capture_output=True, text=True)
        self.assertEqual(result.returncode, 2)
        self.assertIn("nope.json: cannot read", result.stderr)
        code, out = self.gate(base, missing)
        self.assertEqual(code, 2, out)
        self.assertIn("nope.json: cannot read", out)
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
        self.assertEqual(subprocess.run([sys.executable, TOOL], capture_output=True).returncode, 2)
        self.assertEqual(subprocess.run([sys.executable, TOOL, "--bogus"], capture_output=True).returncode, 2)

    def test_machine_label(self):
        self.assertEqual(bench_compare.machine_label("AMD EPYC", 2), "amd-epyc-2cpu")
        self.assertEqual(bench_compare.machine_label("Intel(R) Core(TM) i7-8700 CPU @ 3.20GHz", "12"),
                         "intel-core-i7-8700-cpu-3-20ghz-12cpu")
        label = subprocess.run([sys.executable, TOOL, "--machine-label"], capture_output=True, text=True)
        self.assertEqual(label.returncode, 0)
        self.assertRegex(label.stdout.strip(), r"^[a-z0-9-]+-\d+cpu$")


if __name__ == "__main__":
    unittest.main(verbosity=2)
