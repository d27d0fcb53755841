#!/usr/bin/env bash
# Builds and runs every test twice: in Release (with the full allocation interposer on the cycle)
# and under AddressSanitizer (everything) + UndefinedBehaviorSanitizer (the libraries) with assertions on (where Eigen's
# EIGEN_RUNTIME_NO_MALLOC checks fire too). Usage: scripts/test.sh [release|asan]...
#   scripts/test.sh --fast  the edit-test loop: builds Release and runs only the tests labelled `fast`
#                           (ctest -L fast; about a minute; the slow ones are listed in tests/CMakeLists.txt)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--fast" ]; then
  [ $# -eq 1 ] || { echo "test: --fast takes no other argument" >&2; exit 2; }
  echo "=== dualarm tests: preset release, fast tier (ctest -L fast) ==="
  cmake --preset release
  cmake --build --preset release
  exec ctest --preset release -L fast
fi
presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(release asan)
for p in "${presets[@]}"; do
  echo "=== dualarm tests: preset $p ==="
  cmake --workflow --preset "$p"
done
