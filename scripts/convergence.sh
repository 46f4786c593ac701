#!/usr/bin/env bash
# Convergence study (issue 8): best tree cost against iterations, several seeds.
#
#   scripts/convergence.sh [SCENE] [MAX_ITERATIONS] [SEEDS] [PLANNERS]
#   default: scenarios/bridge.toml 12000 "1 2 3 4 5 6 7 8" "mp-arm ada"
#
# Each seed is planned once with the largest budget; `planning.cost_history`
# in plan.json (one sample per improvement of the tree's best path) gives the
# best cost the same run had reached after any smaller budget (the tree grown
# in the first N iterations does not depend on the total budget). The table
# prints, per planner and budget, the median best cost over the seeds and its
# ratio to the median at the largest budget; pick the default budget as the
# smallest N whose median is within ~2 % of the median at 4N.
set -euo pipefail
cd "$(dirname "$0")/.."
SCENE=${1:-scenarios/bridge.toml}
MAX=${2:-12000}
SEEDS=${3:-"1 2 3 4 5 6 7 8"}
PLANNERS=${4:-"mp-arm ada"}
BIN=${ARSLRM:-target/release/arslrm}
OUT=${OUT:-$(mktemp -d /tmp/arslrm-convergence.XXXXXX)}
for p in $PLANNERS; do
  for s in $SEEDS; do
    "$BIN" plan "$SCENE" --planner "$p" --seed "$s" --iterations "$MAX" --quiet \
      --out "$OUT/$p-$s" > /dev/null
  done
done
python3 - "$OUT" "$MAX" "$PLANNERS" "$SEEDS" <<'PY'
import json, statistics, sys
out, mx, planners, seeds = sys.argv[1], int(sys.argv[2]), sys.argv[3].split(), sys.argv[4].split()
budgets = [b for b in (250, 500, 750, 1000, 1500, 2000, 3000, 4000, 6000, 8000, 12000, 16000, 24000) if b <= mx]
print(f"# {out}: best tree cost (J) vs iterations, median over seeds {' '.join(seeds)}")
for p in planners:
    best = {b: [] for b in budgets}
    final = []
    for s in seeds:
        d = json.load(open(f"{out}/{p}-{s}/plan.json"))["planning"]
        h = d["cost_history"]
        for b in budgets:
            c = [x["cost"] for x in h if x["iteration"] <= b]
            best[b].append(min(c) if c else float("inf"))
        final.append(d["cost"])
    med = {b: statistics.median(best[b]) for b in budgets}
    print(f"\n{p}: budget | median | /median(max) | /median(4x) | solved")
    for b in budgets:
        r4 = med[b] / med[4 * b] if 4 * b in med else float("nan")
        n = sum(1 for c in best[b] if c < float("inf"))
        print(f"{p:7s} {b:6d} | {med[b]:10.1f} | {med[b] / med[budgets[-1]]:.4f} | {r4:.4f} | {n}/{len(seeds)}")
    print(f"{p}: median cost after shortcuts at {mx}: {statistics.median(final):.1f}")
PY
