#!/usr/bin/env python3
"""How far one policy's evaluation moves when only the planner's discretisation changes: compares two
`planner-host evaluate --json` runs of the same world (same starts, seed and trials), start by start
and policy by policy. Not part of CI; python3 only.

    planner-host evaluate --scenario A.toml --trials 1000 --sim continuous --json > a.json
    planner-host evaluate --scenario B.toml --trials 1000 --sim continuous --json > b.json
    python3 scripts/planner_spread.py a.json b.json

A.toml and B.toml differ in a planner setting only (e.g. `solver.quadrature_points` 89 and 91: two
equally valid discretisations of the same wind law), so both runs fly the same random worlds. Per
policy: how many starts have mean costs that differ by more than one and two standard errors of the
difference (unpaired, sqrt(SE_a² + SE_b²): the runs' flights are not paired here, which overstates
the error and so undercounts), the largest differences, and the mean absolute difference.
"""
import json
import math
import sys


def rows(path):
    try:
        with open(path) as f:
            d = json.load(f)
        out = {(r["start"], r["policy"]): r for r in d["rows"]}
        return out, (d["sim"], d["trials"], d["seed"])
    except (OSError, ValueError, KeyError, TypeError) as e:
        sys.exit(f"{path}: not the JSON of `planner-host evaluate --json` ({type(e).__name__}: {e})")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    (a, run_a), (b, run_b) = rows(sys.argv[1]), rows(sys.argv[2])
    if run_a != run_b or a.keys() != b.keys():
        sys.exit(f"the two runs differ in simulator, trials, seed, starts or policies: {run_a} against {run_b}")
    print(f"{sys.argv[1]} against {sys.argv[2]}: {run_a[0]} simulator, {run_a[1]} flights, seed {run_a[2]}")
    for policy in sorted({p for _, p in a}):
        diffs = []
        for (start, p), ra in sorted(a.items()):
            if p != policy:
                continue
            rb = b[(start, p)]
            diff = rb["mean_cost_h"] - ra["mean_cost_h"]
            se = math.hypot(ra["mean_cost_se_h"], rb["mean_cost_se_h"])
            diffs.append((start, diff, se))
        over1 = [x for x in diffs if abs(x[1]) > x[2]]
        over2 = [x for x in diffs if abs(x[1]) > 2 * x[2]]
        mean_abs = sum(abs(d) for _, d, _ in diffs) / len(diffs)
        print(f"  {policy}: {len(diffs)} starts; differ by > 1 SE: {len(over1)}, by > 2 SE: {len(over2)}; "
              f"mean |difference| {mean_abs:.3f} h")
        for start, diff, se in sorted(over2, key=lambda x: -abs(x[1]))[:6]:
            print(f"    {start}: {diff:+.3f} ± {se:.3f} h")


if __name__ == "__main__":
    main()
