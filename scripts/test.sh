#!/usr/bin/env bash
# Builds and runs every test twice: in Release (with the full allocation interposer on the cycle)
# and under AddressSanitizer (everything) + UndefinedBehaviorSanitizer (the libraries) with assertions on (where Eigen's
# EIGEN_RUNTIME_NO_MALLOC checks fire too). Usage: scripts/test.sh [release|asan]...
set -euo pipefail
cd "$(dirname "$0")/.."
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(release asan)
for p in "${presets[@]}"; do
  echo "=== dualarm tests: preset $p ==="
  cmake --workflow --preset "$p"
done
