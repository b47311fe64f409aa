#!/usr/bin/python3
"""Olson 2006, figure (a) right: chi2 against time and against iterations (log-log) for Gauss-Seidel, MLR
and SGD from dead reckoning, with chi2* (Ceres' optimum) as a dashed line, from one comparison JSON of
experiments/olson2006.

    olson2006_chi2.py results/olson2006/comparison_input_M3500_g2o.json OUT.png [--budgets 1,20]

--budgets draws thin vertical lines at the time budgets of the map panels (olson_panels). The traces are
the JSON's (olson2006 thins them to about 20 points per decade); the start (iteration 0, 0 s) cannot sit on
a log axis and is given in the title instead.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lbcharts  # noqa: E402


def main():
    budgets_option = ("--budgets", {"default": "", "help": "comma-separated seconds"})
    args, c = lbcharts.start(__doc__, "olson2006_chi2", "comparison", [budgets_option])
    budgets = [float(b) for b in args.budgets.split(",") if b]

    plt = lbcharts.plt
    fig, (by_time, by_iteration) = plt.subplots(1, 2, figsize=(10, 4), sharey=True, layout="constrained")
    chi2_star = c["chi2_star"]
    for engine in ("gauss-seidel", "mlr", "sgd"):
        e = c["engines"][engine]
        trace = e["trace"]
        label = "%s (%s iterations, %.3g s)" % (lbcharts.ENGINE_NAMES[engine], f"{e['iterations']:,}", e["seconds"])
        colour = lbcharts.ENGINE_COLOURS[engine]
        chi2 = [t["chi2"] for t in trace]
        x, y = lbcharts.positive([t["seconds"] for t in trace], chi2, True, True)
        by_time.plot(x, y, color=colour, label=label, linewidth=1.5)
        x, y = lbcharts.positive([t["iteration"] for t in trace], chi2, True, True)
        by_iteration.plot(x, y, color=colour, label=label, linewidth=1.5)
    for ax, xlabel in ((by_time, "engine time (s)"), (by_iteration, "iterations (passes, sweeps, cycles)")):
        ax.axhline(chi2_star, color="black", linestyle="--", linewidth=1, label="χ²* = %.6g (Ceres)" % chi2_star)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
    for b in budgets:
        by_time.axvline(b, color="0.6", linewidth=0.8, linestyle=":")
    by_time.set_ylabel("χ²")
    by_iteration.legend(loc="upper right", fontsize=8)
    provenance = c.get("provenance", {})
    fig.suptitle(
        "%s: χ² from dead reckoning (start %.3g), %g s per engine; %s"
        % (c["input"], c["initial_chi2"], c["options"]["seconds_per_engine"], provenance.get("git_sha", "")[:12]),
        fontsize=10,
    )
    lbcharts.save(fig, args.out, [args.comparison], provenance)


if __name__ == "__main__":
    main()
