#!/usr/bin/env python3
"""Solve time of pymdptoolbox's ValueIteration against ours on the default MDP. A benchmark,
not part of CI. Needs python3 with numpy, scipy and pymdptoolbox (`pip install numpy scipy pymdptoolbox`).

    cargo build --release -p planner-host && python3 scripts/pymdptoolbox_ratio.py [--mode 2d|3d] [--repeat N] [--evaluation-sweeps M]

Exports the MDP with `planner-host export-mdp` (which also solves it with our code and records our
solve time from `plan --json`), converts it to pymdptoolbox's form — one sparse S×S matrix per action;
an action that is not allowed becomes a self-loop with reward −1e9 so it is never chosen, a terminal
state a self-loop with reward 0; rows renormalised from our f32 storage to pymdptoolbox's 1e-15 test — and times `mdp.ValueIteration(P, R, γ, ε, max_iter)`. pymdptoolbox
stops on its own rule (the span of the update below ε·(1−γ)/γ), so the sweep counts can differ; both
are printed. It also checks that the two value functions agree within ε·γ/(1−γ).

`--evaluation-sweeps M` times our solve with M policy-evaluation sweeps after each Bellman sweep
(`planner-host plan --evaluation-sweeps M`, modified policy iteration: the same stopping rule and
bound, fewer Bellman sweeps); pymdptoolbox still runs its `ValueIteration`, and the values compared are
still those of our plain value iteration (`export-mdp`).

`--repeat N` (default 1) times both solvers N times, alternating (ours: N `plan --json` runs, each its
own process; pymdptoolbox: N `ValueIteration` runs on the one converted MDP), prints every pair and the
ratio of the two medians: on a shared machine one run of either can land in a slow moment.
"""
import json, os, statistics, subprocess, sys, tempfile, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "planner-host")


def main():
    import numpy as np
    import scipy.sparse as sp
    import mdptoolbox.mdp

    mode = sys.argv[sys.argv.index("--mode") + 1] if "--mode" in sys.argv else "3d"
    repeat = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 1
    if repeat < 1:
        sys.exit("--repeat: at least 1")
    evaluation = sys.argv[sys.argv.index("--evaluation-sweeps") + 1] if "--evaluation-sweeps" in sys.argv else "0"

    def plan():
        args = [BIN, "plan", "--mode", mode, "--json", "--evaluation-sweeps", evaluation]
        out = subprocess.run(args, capture_output=True, text=True, check=True)
        return json.loads(out.stdout)

    ours = plan()
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "mdp.npz")
        subprocess.run([BIN, "export-mdp", "--mode", mode, "-o", path], check=True, capture_output=True)
        z = np.load(path)
        succ, prob, reward, valid, terminal = z["succ"], z["prob"], z["reward"], z["valid"], z["terminal"]
        gamma, epsilon, max_iter = float(z["gamma"]), float(z["epsilon"]), int(z["max_iter"])
        value = z["value"]
    t0 = time.perf_counter()
    S, A, K = succ.shape
    P, R = [], np.zeros((S, A))
    rows_all = np.repeat(np.arange(S), K)
    for a in range(A):
        s_idx, k_idx = np.nonzero(succ[:, a, :] >= 0)
        data = prob[s_idx, a, k_idx]
        cols = succ[s_idx, a, k_idx]
        loops = np.nonzero(~valid[:, a])[0]
        m = sp.csr_matrix((np.concatenate([data, np.ones(len(loops))]),
                           (np.concatenate([s_idx, loops]), np.concatenate([cols, loops]))), shape=(S, S))
        m.sum_duplicates()
        # Our probabilities are stored as f32 (rows sum to 1 within ~1e-7); pymdptoolbox demands 1e-15.
        m = sp.diags(1.0 / np.asarray(m.sum(axis=1)).ravel()) @ m
        P.append(sp.csr_matrix(m))
        R[:, a] = np.where(valid[:, a], reward[:, a], np.where(terminal, 0.0, -1e9))
    setup = time.perf_counter() - t0
    class FixedCap(mdptoolbox.mdp.ValueIteration):
        """pymdptoolbox's iteration bound (`_boundIter`) walks the S×S columns one by one (hours at
        the default's ~44 000 states); we keep our sweep cap instead. Its iterations are untouched."""

        def _boundIter(self, epsilon):
            pass

    # Its input check is also quadratic on sparse matrices; our export test already checks the rows.
    mdptoolbox.mdp._util.check = lambda transitions, reward: None
    t1 = time.perf_counter()
    vi = FixedCap(P, R, gamma, epsilon, max_iter)
    setup += time.perf_counter() - t1  # its constructor checks the matrices and bounds the iterations
    t2 = time.perf_counter()
    vi.run()
    theirs = time.perf_counter() - t2
    pairs = [(theirs, ours["seconds"]["solve"])]
    for _ in range(repeat - 1):
        again = FixedCap(P, R, gamma, epsilon, max_iter)
        t = time.perf_counter()
        again.run()
        pairs.append((time.perf_counter() - t, plan()["seconds"]["solve"]))
    diff = np.max(np.abs(np.array(vi.V) - value))
    print(f"{mode}: {S} states (incl. the failure state) × {A} actions")
    print(f"pymdptoolbox ValueIteration: set-up (conversion + constructor) {setup:.2f} s, iterations {theirs:.2f} s, {vi.iter} iterations")
    print(f"planner-host: transitions {ours['seconds']['transitions']:.2f} s, solve {ours['seconds']['solve']:.3f} s, "
          f"{ours['sweeps']} sweeps (+ {ours['evaluation_sweeps']} policy-evaluation sweeps)")
    print(f"solve-time ratio pymdptoolbox / planner-host: {theirs / ours['seconds']['solve']:.1f}")
    if repeat > 1:
        for k, (t, o) in enumerate(pairs):
            print(f"  run {k + 1}: pymdptoolbox {t:.3f} s, planner-host {o:.4f} s, ratio {t / o:.1f}")
        theirs_m = statistics.median(t for t, _ in pairs)
        ours_m = statistics.median(o for _, o in pairs)
        print(f"median of {repeat}: pymdptoolbox {theirs_m:.3f} s, planner-host {ours_m:.4f} s, ratio of the medians {theirs_m / ours_m:.1f}")
    print(f"max |V_pymdptoolbox − V_ours| = {diff:.4f} (bound ε·γ/(1−γ) = {epsilon * gamma / (1 - gamma):.3f})")


if __name__ == "__main__":
    main()
