#!/usr/bin/env python3
"""Planning time per decision of a study, per method: median and 90th percentile of plan_ms.

Usage:
    tools/plan_times.py DIR [DIR ...]

DIR is what `clutterpick demo --out DIR` or `clutterpick evaluate --out DIR` wrote: plan_ms of
every step is in DIR/timing.json, and whether the step searched (simulations > 0) in
DIR/results.json. Printed per DIR, as Markdown: for each method, the decisions that ran a
search (as docs/benchmarks.md counts them) with their median and 90th percentile plan_ms, and
their model calls (which, unlike the times, repeat exactly), and the same times over every
step (a grasp the rule takes at once plans in about 0 ms). Percentiles
interpolate between the sorted values, as the study's own timing.json does.

Example:
    build/clutterpick demo --out demo-out && tools/plan_times.py demo-out
"""

import json
import os
import sys


def percentile(values, q):
    if not values:
        return None
    v = sorted(values)
    position = q * (len(v) - 1)
    lo = int(position)
    hi = min(len(v) - 1, lo + 1)
    return v[lo] + (position - lo) * (v[hi] - v[lo])


def table(directory):
    with open(os.path.join(directory, "timing.json"), encoding="utf-8") as fh:
        timing = json.load(fh)
    with open(os.path.join(directory, "results.json"), encoding="utf-8") as fh:
        results = json.load(fh)
    searched, every, calls = {}, {}, {}
    for t, e in zip(timing["episodes"], results["episodes"]):
        if (t["scene"], t["method"]) != (e["scene"], e["method"]):
            sys.exit(f"plan_times.py: {directory}: timing.json and results.json disagree")
        for ms, step in zip(t["plan_ms"], e["steps"]):
            every.setdefault(e["method"], []).append(ms)
            if step.get("simulations", 0) > 0:
                searched.setdefault(e["method"], []).append(ms)
                calls.setdefault(e["method"], []).append(step.get("model_calls", 0))
    def cell(values, q):
        p = percentile(values, q)
        return "–" if p is None else f"{p:.1f}"

    out = [f"`{directory}`", "",
           "| method | searched decisions | median ms | p90 ms | model calls median | p90 "
           "| every step | median ms | p90 ms |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for method, all_ms in every.items():
        s, c = searched.get(method, []), calls.get(method, [])
        out.append(f"| {method} | {len(s)} | {cell(s, 0.5)} | {cell(s, 0.9)} | {cell(c, 0.5)} "
                   f"| {cell(c, 0.9)} | {len(all_ms)} | {cell(all_ms, 0.5)} | "
                   f"{cell(all_ms, 0.9)} |")
    return "\n".join(out) + "\n"


def main():
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        sys.exit(__doc__)
    print("\n".join(table(d) for d in sys.argv[1:]), end="")


if __name__ == "__main__":
    main()
