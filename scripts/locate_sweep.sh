#!/bin/sh
# The locate sweep of docs/vision.md ("Visual servoing"): every Table I object at N random
# reachable placements (seeds 1000..1000+N-1, the same placements as tests/firmware/test_locate.cpp
# with DUALARM_LOCATE_SWEEP=N), one JSON line per run, then a summary per object.
# Usage: scripts/locate_sweep.sh [BIN] [N]   (BIN default build/release/bin/dualarm, N default 20)
set -eu
BIN=${1:-build/release/bin/dualarm}
N=${2:-20}
OUT=${OUT:-locate_sweep.jsonl}
: > "$OUT"
i=0
while [ "$i" -lt "$N" ]; do
  for obj in cardboard_box plastic_tub large_ball cooler plastic_bucket; do
    seed=$((1000 + i))
    "$BIN" sim --scenario locate --object "$obj" --object-pose random --seed "$seed" --quiet --json |
      python3 -c "import json,sys; d=json.load(sys.stdin); d['seed']=$seed; print(json.dumps(d))" >> "$OUT" || true
  done
  i=$((i + 1))
done
python3 - "$OUT" <<'PY'
import json, sys
runs = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
print("| object | aligned | aligned after median / max [s] | final pos. err. max [mm] | final rot. err. max [rad] | vision [Hz] | searched |")
print("|---|---:|---:|---:|---:|---:|---:|")
for obj in ["cardboard_box", "plastic_tub", "large_ball", "cooler", "plastic_bucket"]:
    r = [x for x in runs if x["object"] == obj]
    if not r: continue
    ok = [x for x in r if x["status"] == "aligned"]
    t = sorted(x["aligned_after_s"] for x in ok) or [float("nan")]
    pe = max(max(a["position_error_mm"] for a in x["arms"].values()) for x in r)
    re = max(max(a["orientation_error_rad"] for a in x["arms"].values()) for x in r)
    hz = min(x["vision_rate_hz"] for x in r)
    searched = sum(1 for x in r if x.get("search_legs", 0) > 0)
    print(f"| {obj} | {len(ok)}/{len(r)} | {t[len(t)//2]:.2f} / {t[-1]:.2f} | {pe:.2f} | {re:.4f} | {hz:.1f} | {searched} |")
PY
