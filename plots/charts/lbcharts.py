"""Shared pieces of loopbench's charts: one look, deterministic PNGs, and data pulled out of result JSON.

Run with Debian's /usr/bin/python3 and python3-matplotlib (scripts/setup.sh installs it). Charts use the
Agg back-end at a fixed size and dpi with a fixed font and no date or version in the file, so the same data
give the same bytes with the same matplotlib. The colours are matplotlib's tab10, the same palette as the
maps (plots/include/loopbench/plots/scene.h), so an engine has one colour everywhere.
"""

import argparse
import json
import os
import sys

EXIT_BAD_INPUT = 3
EXIT_MISSING_TOOL = 4

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # reported by the caller: a chart step that finds its tool missing says so, continues
    matplotlib = None
    plt = None

DPI = 150
ENGINE_COLOURS = {
    "gauss-seidel": "tab:green",
    "mlr": "tab:purple",
    "sgd": "tab:blue",
    "ceres": "tab:gray",
    "treemap": "tab:red",
    "ekf": "tab:brown",
}
ENGINE_NAMES = {
    "gauss-seidel": "Gauss-Seidel",
    "mlr": "Multi-level relaxation",
    "sgd": "SGD (Olson)",
    "ceres": "Ceres",
    "treemap": "Treemap",
}


def require_matplotlib(program):
    """Exits with EXIT_MISSING_TOOL and a clear message when matplotlib is not importable."""
    if matplotlib is None:
        sys.stderr.write(
            "%s: matplotlib is missing (Debian: apt-get install python3-matplotlib; run with "
            "/usr/bin/python3); chart skipped\n" % program
        )
        sys.exit(EXIT_MISSING_TOOL)


def start(doc, program, source, options=()):
    """The start every chart script shares: parses the command line (`source`, a JSON file, then `out`,
    then `options`, (flag, argparse keywords) pairs), checks matplotlib, loads the JSON and sets the style.
    Returns (args, data)."""
    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    parser.add_argument(source)
    parser.add_argument("out")
    for flag, keywords in options:
        parser.add_argument(flag, **keywords)
    args = parser.parse_args()
    require_matplotlib(program)
    data = load_json(getattr(args, source))
    style()
    return args, data


def style():
    """The one look of every chart (call before making figures)."""
    plt.rcdefaults()
    plt.rcParams.update(
        {
            "font.family": "DejaVu Sans",
            "font.size": 9,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "legend.frameon": False,
            "savefig.dpi": DPI,
            "svg.hashsalt": "loopbench",
            "path.simplify": False,
        }
    )


def save(fig, path, sources=(), provenance=None):
    """Writes `fig` as a PNG, and closes it. Text chunks: "Source" (the data files), the data's git sha and
    the command line; no date or software version, so reruns on the same data give the same bytes."""
    directory = os.path.dirname(path)
    if directory:
        os.makedirs(directory, exist_ok=True)
    metadata = {"Software": None}
    if sources:
        metadata["Source"] = " ".join(sources)
    if provenance and provenance.get("git_sha"):
        metadata["Comment"] = "data from loopbench %s" % provenance["git_sha"]
    fig.savefig(path, dpi=DPI, metadata=metadata)
    plt.close(fig)


def load_json(path):
    """The parsed file; a missing or malformed file exits with EXIT_BAD_INPUT and the file's name."""
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        sys.stderr.write("error: %s: %s\n" % (path, e))
        sys.exit(EXIT_BAD_INPUT)


def select(data, path):
    """Values at a dotted path with [*] for every element of a list and [N] for one:
    select(d, "engines.sgd.trace[*].seconds") -> [0.0, 0.0007, ...]. A path without [*] gives one value.
    Raises KeyError naming the path when a key is missing."""
    values, many = [data], False
    for part in path.split("."):
        key, _, rest = part.partition("[")
        if key:
            try:
                values = [v[key] for v in values]
            except (KeyError, TypeError):
                raise KeyError("%s: no '%s'" % (path, key)) from None
        while rest:
            index, _, rest = rest.partition("]")
            rest = rest[1:] if rest.startswith("[") else rest
            if index == "*":
                values = [item for v in values for item in v]
                many = True
            else:
                values = [v[int(index)] for v in values]
    return values if many else values[0]


def positive(xs, ys, x_log, y_log):
    """The (x, y) pairs a log axis can show (positive), as two lists."""
    pairs = [(x, y) for x, y in zip(xs, ys) if (not x_log or x > 0) and (not y_log or y > 0)]
    return [p[0] for p in pairs], [p[1] for p in pairs]
