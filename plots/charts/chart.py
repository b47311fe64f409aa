#!/usr/bin/python3
"""A line chart from result JSON, described by a small spec: per-step time series, chi2 traces, log-log
complexity plots. The figures of every experiment use it, so an experiment only has to write its JSON.

    chart.py SPEC.json OUT.png [--data DIR]

SPEC (every key but "series" optional; paths of "file" are relative to --data, default the current
directory):

    {"title": "Treemap on the building: time per step",
     "xlabel": "step", "ylabel": "s per step", "xscale": "linear", "yscale": "log",
     "size": [8, 4],
     "series": [{"file": "treemap/building.json", "x": "steps[*].step", "y": "steps[*].seconds",
                 "label": "treemap", "engine": "treemap", "style": "line"}],
     "hlines": [{"y": 137.9, "label": "χ²*"}, {"file": "x.json", "y": "chi2_star", "label": "χ²*"}],
     "vlines": [{"x": 1234, "label": "loop closed"},
                {"file": "x.json", "x": "a.b", "label": "event", "optional": true}],
     "slopes": [{"slope": 1, "label": "O(n)"}, {"slope": 1.5, "label": "O(n^1.5)"}]}

- "x" and "y" are paths into the JSON (lbcharts.select: dots, [*] for every element, [N] for one); without
  "x" the x values are 0, 1, 2, ...  "style" is "line" (default), "points" or "steps".
- "engine" picks the engine's colour (lbcharts.ENGINE_COLOURS); "colour" gives one directly.
- "slopes" draws dashed reference lines y ~ x^slope through the first series' first point (log-log).
- On a log axis, points that are not positive are left out.
- An "optional" line read from a file is left out when its path is missing or null there.

Exit status: 0 ok, 2 bad usage, 3 bad input (a data file or a path in it missing), 4 matplotlib missing.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lbcharts  # noqa: E402


def values(spec_item, key, data_dir, what):
    data = lbcharts.load_json(os.path.join(data_dir, spec_item["file"]))
    try:
        return lbcharts.select(data, spec_item[key])
    except (KeyError, IndexError, TypeError, ValueError) as e:
        sys.stderr.write("error: %s: %s: %s\n" % (spec_item["file"], what, e))
        sys.exit(lbcharts.EXIT_BAD_INPUT)


def has_value(spec_item, key, data_dir):
    """Whether spec_item[key] selects a non-null value in its file (for "optional" lines)."""
    data = lbcharts.load_json(os.path.join(data_dir, spec_item["file"]))
    try:
        return lbcharts.select(data, spec_item[key]) is not None
    except (KeyError, IndexError, TypeError, ValueError):
        return False


def draw(ax, spec, data_dir):
    """Draws one spec onto `ax` (also usable for subplots by other scripts)."""
    x_log = spec.get("xscale") == "log"
    y_log = spec.get("yscale") == "log"
    first = None
    for i, s in enumerate(spec["series"]):
        ys = values(s, "y", data_dir, "series %d y" % i)
        xs = values(s, "x", data_dir, "series %d x" % i) if "x" in s else list(range(len(ys)))
        if len(xs) != len(ys):
            sys.stderr.write("error: %s: series %d has %d x and %d y values\n" % (s["file"], i, len(xs), len(ys)))
            sys.exit(lbcharts.EXIT_BAD_INPUT)
        xs, ys = lbcharts.positive(xs, ys, x_log, y_log)
        colour = s.get("colour") or lbcharts.ENGINE_COLOURS.get(s.get("engine"))
        style = s.get("style", "line")
        kwargs = {"label": s.get("label"), "color": colour}
        if style == "points":
            ax.plot(xs, ys, linestyle="none", marker=".", markersize=3, **kwargs)
        elif style == "steps":
            ax.step(xs, ys, where="post", linewidth=1.2, **kwargs)
        else:
            ax.plot(xs, ys, linewidth=1.2, **kwargs)
        if first is None and xs:
            first = (xs[0], ys[0], xs[-1])
    for h in spec.get("hlines", []):
        y = values(h, "y", data_dir, "hline") if "file" in h else h["y"]
        ax.axhline(y, color=h.get("colour", "black"), linestyle="--", linewidth=1, label=h.get("label"))
    for v in spec.get("vlines", []):
        if v.get("optional") and "file" in v and not has_value(v, "x", data_dir):
            continue
        x = values(v, "x", data_dir, "vline") if "file" in v else v["x"]
        ax.axvline(x, color=v.get("colour", "0.5"), linestyle=":", linewidth=1, label=v.get("label"))
    if first is not None and first[0] > 0:
        x0, y0, x1 = first
        for r in spec.get("slopes", []):
            ax.plot([x0, x1], [y0, y0 * (x1 / x0) ** r["slope"]], color="0.5", linestyle="--", linewidth=0.8,
                    label=r.get("label"))
    ax.set_xscale(spec.get("xscale", "linear"))
    ax.set_yscale(spec.get("yscale", "linear"))
    ax.set_xlabel(spec.get("xlabel", ""))
    ax.set_ylabel(spec.get("ylabel", ""))
    if spec.get("title"):
        ax.set_title(spec["title"], fontsize=10)
    if any(s.get("label") for s in spec["series"]) or spec.get("hlines") or spec.get("slopes"):
        ax.legend(loc=spec.get("legend", "best"), fontsize=8)


def main():
    data_option = ("--data", {"default": ".", "help": "directory the series' files are relative to"})
    args, spec = lbcharts.start(__doc__, "chart", "spec", [data_option])
    if not spec.get("series"):
        sys.stderr.write("error: %s: no series\n" % args.spec)
        sys.exit(lbcharts.EXIT_BAD_INPUT)
    fig, ax = lbcharts.plt.subplots(figsize=tuple(spec.get("size", [8, 4])), layout="constrained")
    draw(ax, spec, args.data)
    files = [args.spec] + [os.path.join(args.data, s["file"]) for s in spec["series"]]
    lbcharts.save(fig, args.out, files)


if __name__ == "__main__":
    main()
