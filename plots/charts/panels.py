#!/usr/bin/python3
"""Map panels (PNG) laid out in a grid with titles, from a panels.json manifest such as olson_panels writes:

    {"rows": R, "columns": C, "title": "...optional...",
     "panels": [{"file": "sgd_1s.png", "title": "SGD, 1 s budget", "row": 0, "column": 4,
                 "subtitle": "...optional...", "chi2": 273.4, "iteration": 1694, "seconds": 1.107}, ...]}

    panels.py DIR/panels.json OUT.png [--title TEXT]

Files are relative to the manifest. Each panel's second title line is its "subtitle", or else what is known
of chi2, iterations and seconds. Cells without a panel stay empty. The maps are shown pixel for pixel
(figure size from the panels' size), so lines stay as the renderer drew them.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lbcharts  # noqa: E402

TITLE_INCHES = 0.45  # two lines of 9 pt above each panel


def subtitle(p):
    if "subtitle" in p:
        return p["subtitle"]
    parts = []
    if "seconds" in p:
        parts.append("%.3g s" % p["seconds"])
    if "iteration" in p:
        parts.append("%s iterations" % f"{p['iteration']:,}")
    if "chi2" in p:
        parts.append("χ² %.4g" % p["chi2"])
    return ", ".join(parts)


def main():
    args, m = lbcharts.start(__doc__, "panels", "manifest", [("--title", {"default": None})])
    base = os.path.dirname(os.path.abspath(args.manifest))
    plt = lbcharts.plt
    images = {}
    for p in m["panels"]:
        path = os.path.join(base, p["file"])
        try:
            images[p["file"]] = plt.imread(path)
        except OSError as e:
            sys.stderr.write("error: %s: %s\n" % (path, e))
            sys.exit(lbcharts.EXIT_BAD_INPUT)
    height, width = next(iter(images.values())).shape[:2]
    rows, columns = int(m["rows"]), int(m["columns"])
    title = args.title if args.title is not None else m.get("title")
    top = 0.4 if title else 0.0
    cell_w, cell_h = width / lbcharts.DPI, height / lbcharts.DPI + TITLE_INCHES
    fig = plt.figure(figsize=(columns * cell_w, rows * cell_h + top))
    full_h = rows * cell_h + top
    for p in m["panels"]:
        r, c = int(p["row"]), int(p["column"])
        # Axes placed in inches, converted to figure fractions: exact pixel cells, no resampling.
        left = c * cell_w / (columns * cell_w)
        bottom = (full_h - top - (r + 1) * cell_h) / full_h
        ax = fig.add_axes([left, bottom, cell_w / (columns * cell_w), (height / lbcharts.DPI) / full_h])
        ax.imshow(images[p["file"]], interpolation="none")
        ax.set_axis_off()
        ax.set_title("%s\n%s" % (p["title"], subtitle(p)), fontsize=9, pad=3)
        if "scale_bar_metres" in p and p["scale_bar_metres"]:
            ax.text(0.03, 0.045, "%g m" % p["scale_bar_metres"], transform=ax.transAxes, fontsize=7, va="bottom")
    if title:
        fig.suptitle(title, y=1 - 0.1 / full_h, va="top", fontsize=11)
    sources = [args.manifest] + ([m["comparison"]] if "comparison" in m else [])
    lbcharts.save(fig, args.out, sources, m.get("provenance"))


if __name__ == "__main__":
    main()
