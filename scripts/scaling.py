#!/usr/bin/env python3
"""Scaling table of the planner: build + solve time, sweeps and peak memory from the default
size up to the large scenario, with the large scenario's settings (quadrature transitions, modified
policy iteration) on the same real soundings and the same 505 km square.

    cargo build --release -p planner-host && python3 scripts/scaling.py [--monte-carlo]

Prints a Markdown table. `--monte-carlo` uses the paper's N = 1000 Monte Carlo and plain value
iteration instead (slow beyond the default size). A benchmark, not a test: timings depend on the machine.
"""
import json, os, re, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "planner-host")
LARGE = os.path.join(ROOT, "scenarios", "large-101x101x21.toml")
SIZES = [(21, 11), (41, 13), (61, 15), (81, 17), (101, 21)]
SIDE_M = 505_000.0


def scenario(n, nz, monte_carlo):
    text = open(LARGE).read()
    text = re.sub(r"^nx = \d+", f"nx = {n}", text, flags=re.M)
    text = re.sub(r"^ny = \d+", f"ny = {n}", text, flags=re.M)
    text = re.sub(r"^nz = \d+", f"nz = {nz}", text, flags=re.M)
    text = re.sub(r"^cell_m = [0-9.]+", f"cell_m = {SIDE_M / n:.1f}", text, flags=re.M)
    scale = lambda c: round(int(c) * (n - 1) / 100)
    text = re.sub(r"^goal = \[(\d+), (\d+)\]", lambda m: f"goal = [{scale(m[1])}, {scale(m[2])}]", text, flags=re.M)
    text = re.sub(r"^cell = \[(\d+), (\d+)\]", lambda m: f"cell = [{scale(m[1])}, {scale(m[2])}]", text, flags=re.M)
    if monte_carlo:
        text = text.replace('transitions = "quadrature" ', 'transitions = "monte-carlo"')
        text = re.sub(r"^evaluation_sweeps = \d+", "evaluation_sweeps = 0", text, flags=re.M)
    return text


def main():
    monte_carlo = "--monte-carlo" in sys.argv
    print("| cells | layers | states | transitions (s) | solve (s) | Bellman sweeps | s per Bellman sweep | evaluation sweeps | s per evaluation sweep | total (s) | peak RSS (MiB) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n, nz in SIZES:
        with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
            f.write(scenario(n, nz, monte_carlo))
            path = f.name
        # The scenario's relative soundings path is a builtin, so the temporary folder does not matter.
        out = subprocess.run(["/usr/bin/time", "-f", "%M", BIN, "plan", "--scenario", path, "--json"],
                             capture_output=True, text=True, check=True)
        os.unlink(path)
        v = json.loads(out.stdout)
        rss_mib = int(out.stderr.strip().splitlines()[-1]) / 1024
        sweeps, evals = v["sweeps"], v.get("evaluation_sweeps", 0)
        t, s = v["seconds"]["transitions"], v["seconds"]["solve"]
        total = sum(v["seconds"].values())
        print(f"| {n}×{n} | {nz} | {v['states']:,} | {t:.2f} | {s:.2f} | {sweeps} | {v['seconds_per_sweep']:.3f} | {evals} | {v['seconds_per_evaluation_sweep']:.3f} | {total:.2f} | {rss_mib:.0f} |")


if __name__ == "__main__":
    main()
