#!/usr/bin/env bash
# The lockstep fingerprint of every scenario: the SHA-256 of each run's per-cycle CSV log (and, for
# locate, which writes no log, of its JSON summary without the wall-clock fields), all with the
# same seed. A refactoring that claims "behaviour unchanged" must leave every line identical:
#   scripts/scenario_hashes.sh build/release/bin/dualarm > /tmp/after.txt
#   diff tests/data/scenario_hashes.txt /tmp/after.txt
# Usage: scripts/scenario_hashes.sh [--check FILE] [BIN] [SCENARIO...]
#   (BIN default build/release/bin/dualarm; scenarios default all)
# Scenarios: reach grasp setpoints tilt sinusoid grasp-slip locate locate-random pick mission
# Prints "<sha256>  <scenario>" per line; exit 1 if a run failed to start (a loop break is a
# result, hashed like any other). With --check FILE: compares each hash with FILE's line for that
# scenario and exits 1 naming every one that differs (the pinned test of tests/CMakeLists.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--help" ] || [ "${1:-}" = "-h" ]; then
  sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
check=""
if [ "${1:-}" = "--check" ]; then
  [ $# -ge 2 ] || { echo "scenario_hashes: --check needs a file" >&2; exit 2; }
  check=$2
  shift 2
  [ -f "$check" ] || { echo "scenario_hashes: $check: no such file" >&2; exit 2; }
fi
BIN=${1:-build/release/bin/dualarm}
shift || true
all=(reach grasp setpoints tilt sinusoid grasp-slip locate locate-random pick mission)
scenarios=("$@")
[ ${#scenarios[@]} -gt 0 ] || scenarios=("${all[@]}")
[ -x "$BIN" ] || { echo "scenario_hashes: $BIN is not built" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Wall-clock fields of the JSON summaries: they differ from run to run by design.
strip_wall() {
  python3 -c '
import json, sys
WALL = {"wall_time_s", "processing_ms_mean", "vision_wall_ms_per_frame", "compute_p50_us", "compute_p99_us"}
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in WALL}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
print(json.dumps(strip(json.load(sys.stdin)), sort_keys=True))'
}

hash_log() {  # name, args...
  local name=$1
  shift
  local log="$work/$name.csv"
  "$BIN" sim "$@" --seed 7 --quiet --json --log "$log" > "$work/$name.json" || [ -s "$log" ] ||
    { echo "scenario_hashes: $name did not run" >&2; exit 1; }
  echo "$(sha256sum < "$log" | cut -d' ' -f1)  $name"
}

hash_summary() {  # name, args...
  local name=$1
  shift
  "$BIN" sim "$@" --seed 7 --quiet --json > "$work/$name.json" || [ -s "$work/$name.json" ] ||
    { echo "scenario_hashes: $name did not run" >&2; exit 1; }
  echo "$(strip_wall < "$work/$name.json" | sha256sum | cut -d' ' -f1)  $name"
}

run_one() {
  case "$1" in
    reach) hash_log reach --scenario reach ;;
    grasp) hash_log grasp --scenario grasp --object cardboard_box ;;
    setpoints) hash_log setpoints --scenario setpoints --object cooler ;;
    tilt) hash_log tilt --scenario tilt --object plastic_tub ;;
    sinusoid) hash_log sinusoid --scenario sinusoid --object plastic_bucket ;;
    grasp-slip) hash_log grasp-slip --scenario setpoints --object cardboard_box --fault slip@12 ;;
    locate) hash_summary locate --scenario locate --object cardboard_box ;;
    locate-random) hash_summary locate-random --scenario locate --object large_ball --object-pose random ;;
    pick) hash_log pick --scenario pick --object plastic_tub ;;
    mission) hash_log mission ;;
    *) echo "scenario_hashes: unknown scenario '$1' (${all[*]})" >&2; exit 2 ;;
  esac
}

status=0
for s in "${scenarios[@]}"; do
  line=$(run_one "$s")
  echo "$line"
  if [ -n "$check" ]; then
    want=$(awk -v s="$s" '$2 == s { print $1 }' "$check")
    got=${line%% *}
    if [ -z "$want" ]; then
      echo "scenario_hashes: $s: no pinned hash in $check" >&2
      status=1
    elif [ "$want" != "$got" ]; then
      echo "scenario_hashes: $s: the lockstep log changed (pinned $want, got $got)" >&2
      status=1
    fi
  fi
done
if [ -n "$check" ] && [ "$status" -eq 0 ]; then echo "scenario_hashes: ${#scenarios[@]} scenarios match $check"; fi
exit "$status"
