#!/usr/bin/env python3
"""Two builds side by side: one criterion bench of revision A and of B (or the
working tree), run alternately, A B B A A B ..., so that a machine whose speed
drifts (the 2-core development VM changed by up to 50 % within minutes) slows
both alike. Prints, per benchmark, each side's fastest and median time over
the rounds, the range of the rounds' paired ratios, and each side's fastest
single sample over all rounds (criterion's `sample.json`, time per
iteration): on a VM whose neighbours steal time in bursts the estimates of
whole rounds scatter, while the fastest samples are those nothing slowed.

    scripts/ab_bench.py sim 4533f32                  # 4533f32 against the working tree
    scripts/ab_bench.py planner HEAD~1 HEAD --filter plan_mp_arm_threads/1000 --rounds 8

A revision is checked out once into target/ab/<commit>/src (a git worktree)
and built into target/ab/<commit>/target (`git worktree remove` it when
done); the working tree builds into target/. The figures are criterion's own estimates (its `bencher` output),
one per benchmark and round.
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BENCHER = re.compile(r"^test (\S+) \.\.\. bench:\s+([\d,]+) ns/iter")


def parse_bencher(text):
    """`{benchmark: ns}` from criterion's `--output-format bencher` lines."""
    out = {}
    for line in text.splitlines():
        m = BENCHER.match(line.strip())
        if m:
            out[m.group(1)] = float(m.group(2).replace(",", ""))
    return out


def fastest_samples(home, names):
    """`{benchmark: ns}`: the fastest sample (time per iteration) of each of
    `names` in the run that just wrote under criterion home `home`."""
    out = {}
    for n in names:
        path = Path(home, *n.split("/"), "new", "sample.json")
        try:
            d = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        out[n] = min(t / i for t, i in zip(d["times"], d["iters"]))
    return out


def summarise(a_runs, b_runs, a_fast, b_fast):
    """Rows `(name, a_min, a_median, b_min, b_median, paired_lo, paired_hi,
    a_fastest, b_fastest)` for the benchmarks both sides measured in every
    round; a paired ratio is B's time over A's in one round, a fastest
    sample the least over all rounds (NaN when criterion wrote none)."""
    names = sorted(set.intersection(*(set(r) for r in a_runs + b_runs)))
    rows = []
    for n in names:
        a = [r[n] for r in a_runs]
        b = [r[n] for r in b_runs]
        paired = [y / x for x, y in zip(a, b)]
        fa = min((r[n] for r in a_fast if n in r), default=float("nan"))
        fb = min((r[n] for r in b_fast if n in r), default=float("nan"))
        rows.append(
            (n, min(a), statistics.median(a), min(b), statistics.median(b), min(paired), max(paired), fa, fb)
        )
    return rows


def bench_executable(src, target, bench):
    """Builds `--bench bench` in `src` into `target`; returns its executable."""
    cmd = ["cargo", "bench", "--bench", bench, "--no-run", "--message-format=json"]
    env = {**os.environ, "CARGO_TARGET_DIR": str(target)}
    p = subprocess.run(cmd, cwd=src, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"building {bench} in {src} failed:\n{p.stderr[-3000:]}")
    for line in p.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg["target"]["name"] == bench and msg.get("executable"):
            return msg["executable"]
    sys.exit(f"cargo built no executable for bench `{bench}` in {src}")


def checkout(rev):
    """(source dir, target dir) of a revision, or of the working tree for None."""
    if rev is None:
        return REPO, REPO / "target"
    sha = subprocess.run(
        ["git", "rev-parse", "--verify", f"{rev}^{{commit}}"], cwd=REPO,
        capture_output=True, text=True,
    )
    if sha.returncode != 0:
        sys.exit(f"not a revision: {rev}")
    sha = sha.stdout.strip()[:12]
    base = REPO / "target" / "ab" / sha
    src = base / "src"
    if not src.exists():
        subprocess.run(["git", "worktree", "add", "--detach", str(src), sha], cwd=REPO, check=True)
    return src, base / "target"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bench", help="criterion bench target (benches/<bench>.rs)")
    ap.add_argument("a", help="revision A")
    ap.add_argument("b", nargs="?", help="revision B (default: the working tree)")
    ap.add_argument("--filter", default="", help="criterion's benchmark filter")
    ap.add_argument("--rounds", type=int, default=6, help="runs of each side (default 6)")
    args = ap.parse_args()
    if args.rounds < 1:
        sys.exit("--rounds must be at least 1")
    sides = []
    for rev in (args.a, args.b):
        src, target = checkout(rev)
        sides.append(bench_executable(src, target, args.bench))
    runs = ([], [])
    fast = ([], [])
    homes = [REPO / "target" / "ab" / f"criterion-{side}" for side in "ab"]
    for k in range(args.rounds):
        order = (0, 1) if k % 2 == 0 else (1, 0)
        for s in order:
            cmd = [sides[s], "--bench", "--noplot", "--output-format", "bencher"]
            cmd += [args.filter] if args.filter else []
            env = {**os.environ, "CRITERION_HOME": str(homes[s])}
            p = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True)
            if p.returncode != 0:
                sys.exit(f"{sides[s]} failed:\n{p.stderr[-3000:]}")
            runs[s].append(parse_bencher(p.stdout))
            fast[s].append(fastest_samples(homes[s], runs[s][-1]))
        print(f"round {k + 1}/{args.rounds} done", file=sys.stderr)
    rows = summarise(*runs, *fast)
    if not rows:
        sys.exit("no benchmark was measured by both sides in every round")
    b_name = args.b or "working tree"
    print(f"A = {args.a}, B = {b_name}, {args.rounds} rounds; times in µs; B/A < 1: B is faster")
    w = max(len(r[0]) for r in rows)
    print(
        f"{'benchmark':<{w}}  {'A min':>10} {'A median':>10} {'B min':>10} {'B median':>10}  B/A median  paired B/A"
        f"  {'A fastest':>10} {'B fastest':>10}  B/A fastest"
    )
    for n, amin, amed, bmin, bmed, lo, hi, fa, fb in rows:
        print(
            f"{n:<{w}}  {amin / 1e3:>10.2f} {amed / 1e3:>10.2f} {bmin / 1e3:>10.2f} {bmed / 1e3:>10.2f}"
            f"  {bmed / amed:>10.3f}  {lo:.3f}-{hi:.3f}  {fa / 1e3:>10.2f} {fb / 1e3:>10.2f}  {fb / fa:>11.3f}"
        )


if __name__ == "__main__":
    main()
