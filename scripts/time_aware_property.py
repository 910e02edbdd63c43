#!/usr/bin/env python3
"""Counts the start points where the time-aware policy is worse than the static one, from the JSON of
`planner-host evaluate --json` on a `[time]` scenario. Not part of CI; python3 only.

    planner-host evaluate --scenario scenarios/igra2-utqiagvik-2010-06-01-lattice.toml --trials 1000 \
        --sim continuous --json > e.json
    python3 scripts/time_aware_property.py e.json [more.json ...]

Per file: how many starts have a time-aware mean cost above the static one by more than one and by more
than two standard errors of the paired difference (`cost_minus_static_h` against
`cost_minus_static_se_h`), how many below it by more than two, the mean of the paired differences over
the starts, and each start worse by more than one standard error.
"""
import json
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for path in sys.argv[1:]:
        try:
            with open(path) as f:
                d = json.load(f)
            rows = [r for r in d["rows"] if r["policy"] == "time-aware"]
            sim, trials = d["sim"], d["trials"]
        except (OSError, ValueError, KeyError, TypeError) as e:
            sys.exit(f"{path}: not the JSON of `planner-host evaluate --json` ({type(e).__name__}: {e})")
        if not rows:
            sys.exit(f"{path}: no time-aware rows (not an evaluation of a [time] scenario?)")
        diff = lambda r: r["cost_minus_static_h"]
        se = lambda r: r["cost_minus_static_se_h"]
        worse1 = [r for r in rows if diff(r) > se(r)]
        worse2 = [r for r in rows if diff(r) > 2 * se(r)]
        better2 = [r for r in rows if diff(r) < -2 * se(r)]
        mean = sum(diff(r) for r in rows) / len(rows)
        print(f"{path}: {len(rows)} starts, {sim} simulator, {trials} flights each")
        print(f"  time-aware worse than static by > 1 SE: {len(worse1)}, by > 2 SE: {len(worse2)}; "
              f"better by > 2 SE: {len(better2)}; mean difference {mean:+.2f} h")
        for r in worse1:
            print(f"  {r['start']}: {diff(r):+.2f} ± {se(r):.2f} h")


if __name__ == "__main__":
    main()
