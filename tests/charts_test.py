#!/usr/bin/python3
"""The chart scripts (plots/charts): JSON path selection, a per-step time series and a log-log chart from a
spec, the Olson chi2 chart and the panel grid on made-up data, byte-stable reruns, and exit codes. Skipped
(exit 77) when matplotlib is missing; nothing here needs ../shared/data."""

import json
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
CHARTS = os.path.join(HERE, "..", "plots", "charts")
sys.path.insert(0, CHARTS)
import lbcharts  # noqa: E402

PYTHON = "/usr/bin/python3"


def run(script, *args):
    return subprocess.run([PYTHON, os.path.join(CHARTS, script), *args], capture_output=True, text=True)


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def read(path):
    with open(path, "rb") as f:
        return f.read()


class Select(unittest.TestCase):
    def test_paths_with_wildcards_and_indices(self):
        d = {"engines": {"sgd": {"trace": [{"chi2": 3}, {"chi2": 2}]}}, "steps": [[1, 2], [3, 4]]}
        self.assertEqual(lbcharts.select(d, "engines.sgd.trace[*].chi2"), [3, 2])
        self.assertEqual(lbcharts.select(d, "engines.sgd.trace[1].chi2"), 2)
        self.assertEqual(lbcharts.select(d, "steps[*][1]"), [2, 4])
        with self.assertRaises(KeyError):
            lbcharts.select(d, "engines.mlr.trace")

    def test_positive_drops_what_a_log_axis_cannot_show(self):
        self.assertEqual(lbcharts.positive([0, 1, 2], [5, 0, 7], True, True), ([2], [7]))
        self.assertEqual(lbcharts.positive([0, 1], [5, 6], False, True), ([0, 1], [5, 6]))


class Charts(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="charts_test_")

    def write(self, name, data):
        path = os.path.join(self.dir, name)
        with open(path, "w", encoding="utf-8") as f:
            json.dump(data, f)
        return path

    def test_time_series_from_a_spec_is_byte_stable(self):
        self.write("run.json", {"steps": [{"step": i, "seconds": 1e-4 * (1 + i % 7)} for i in range(200)]})
        spec = self.write(
            "spec.json",
            {"title": "per step", "xlabel": "step", "ylabel": "s", "yscale": "log", "size": [6, 3],
             "series": [{"file": "run.json", "x": "steps[*].step", "y": "steps[*].seconds", "engine": "treemap",
                         "label": "treemap"}],
             "vlines": [{"x": 120, "label": "loop closed"}]},
        )
        a, b = os.path.join(self.dir, "a.png"), os.path.join(self.dir, "b.png")
        for out in (a, b):
            r = run("chart.py", spec, out, "--data", self.dir)
            self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(png_size(a), (900, 450))  # 6 x 3 in at 150 dpi
        self.assertEqual(read(a), read(b))

    def test_log_log_with_reference_slopes(self):
        self.write("n.json", {"n": [100, 1000, 10000], "t": [0.01, 0.1, 1.0]})
        spec = self.write(
            "spec.json",
            {"xscale": "log", "yscale": "log", "series": [{"file": "n.json", "x": "n", "y": "t", "style": "points"}],
             "slopes": [{"slope": 1, "label": "O(n)"}, {"slope": 1.5, "label": "O(n^1.5)"}]},
        )
        out = os.path.join(self.dir, "loglog.png")
        r = run("chart.py", spec, out, "--data", self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(png_size(out), (1200, 600))  # the default 8 x 4 in

    def test_optional_line_is_left_out_when_its_value_is_null(self):
        self.write("run.json", {"t": [1, 2, 3], "event": {"at": None}, "other": {"at": 1}})
        chart = {"series": [{"file": "run.json", "y": "t"}], "size": [4, 2]}

        def draw(vlines, name):  # one spec path, so that the PNGs' provenance text is the same
            spec = self.write("spec.json", {**chart, "vlines": vlines})
            out = os.path.join(self.dir, name)
            return run("chart.py", spec, out, "--data", self.dir), out

        results = [draw(v, n) for v, n in (([{"file": "run.json", "x": "event.at", "optional": True}], "a.png"),
                                              ([], "b.png"),
                                              ([{"file": "run.json", "x": "other.at", "optional": True}], "c.png"))]
        for r, _ in results:
            self.assertEqual(r.returncode, 0, r.stderr)
        (_, a), (_, b), (_, c) = results
        self.assertEqual(read(a), read(b))
        self.assertNotEqual(read(c), read(b))
        r, _ = draw([{"file": "run.json", "x": "missing.at"}], "d.png")
        self.assertEqual(r.returncode, lbcharts.EXIT_BAD_INPUT)

    def test_missing_data_is_bad_input(self):
        spec = self.write("spec.json", {"series": [{"file": "nowhere.json", "y": "a"}]})
        r = run("chart.py", spec, os.path.join(self.dir, "x.png"), "--data", self.dir)
        self.assertEqual(r.returncode, lbcharts.EXIT_BAD_INPUT)
        self.assertIn("nowhere.json", r.stderr)
        self.write("bad.json", {"a": 1})
        spec = self.write("spec2.json", {"series": [{"file": "bad.json", "y": "b[*]"}]})
        r = run("chart.py", spec, os.path.join(self.dir, "x.png"), "--data", self.dir)
        self.assertEqual(r.returncode, lbcharts.EXIT_BAD_INPUT)

    def test_olson_chi2_chart_and_panel_grid(self):
        trace = lambda k: [{"iteration": i, "seconds": 1e-3 * i, "chi2": 1e5 / (1 + k * i)} for i in range(50)]
        engines = {e: {"trace": trace(k + 1), "iterations": 49, "seconds": 0.049}
                   for k, e in enumerate(("gauss-seidel", "mlr", "sgd"))}
        comparison = self.write(
            "comparison_x.json",
            {"input": "x", "chi2_star": 100.0, "initial_chi2": 1e5, "engines": engines,
             "options": {"seconds_per_engine": 0.05}, "provenance": {"git_sha": "abc"}},
        )
        out = os.path.join(self.dir, "chi2.png")
        r = run("olson2006_chi2.py", comparison, out, "--budgets", "0.01,0.05")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(png_size(out), (1500, 600))

        # Two 60x40 panels in a 1 x 3 grid, written with matplotlib itself.
        plt = lbcharts.plt
        for name in ("a.png", "b.png"):
            plt.imsave(os.path.join(self.dir, name), [[[1.0, 1.0, 1.0]] * 60] * 40)
        manifest = self.write(
            "panels.json",
            {"rows": 1, "columns": 3, "panels": [
                {"file": "a.png", "title": "Input", "row": 0, "column": 0, "chi2": 5.0},
                {"file": "b.png", "title": "SGD", "row": 0, "column": 2, "seconds": 1.0, "iteration": 10}]},
        )
        out = os.path.join(self.dir, "grid.png")
        r = run("panels.py", manifest, out, "--title", "grid")
        self.assertEqual(r.returncode, 0, r.stderr)
        width, height = png_size(out)
        self.assertEqual(width, 180)  # three 60 px cells, pixel for pixel
        self.assertGreater(height, 40)


if __name__ == "__main__":
    if lbcharts.matplotlib is None:
        print("matplotlib is missing: skipped")
        sys.exit(77)
    lbcharts.style()
    unittest.main()
