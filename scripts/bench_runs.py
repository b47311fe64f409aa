"""Google Benchmark JSON runs for the performance gate (scripts/bench_compare.py): reading one or several
files of one binary as a single run, and the machine label that names a stored baseline's directory.
"""

import json
import os
import re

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


def load(path):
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
    return data


class Run:
    """The repetitions of one binary, from one or several JSON files: the first file's context and, per
    benchmark, the rows of every repetition in file order."""

    def __init__(self, paths):
        self.path = paths[0] if len(paths) == 1 else "%s (+%d more)" % (paths[0], len(paths) - 1)
        self.context = None
        self.rows = {}  # run name -> rows
        self.errors = {}
        for path in paths:
            data = load(path)
            self.context = self.context or data["context"]
            for row in data["benchmarks"]:
                self.add(path, row)

    def add(self, path, row):
        if not isinstance(row, dict) or "name" not in row:
            raise BadInput("%s: a benchmark entry has no name" % path)
        if row.get("run_type", "iteration") != "iteration":
            return  # aggregates (mean, median, ...) are recomputed from the repetitions
        name = row.get("run_name", row["name"])
        if row.get("error_occurred"):
            self.errors[name] = row.get("error_message", "error")
            return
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
