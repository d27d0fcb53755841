#!/usr/bin/env bash
# Installs the Debian packages dualarm needs. Idempotent and non-interactive; run as root
# (or with sudo available). Usage: scripts/setup.sh [--no-update] [--fuzz]
#   --fuzz  also clang-14 and its sanitizer runtimes, for the libFuzzer targets (scripts/fuzz.sh);
#           the build and the tests (scripts/test.sh) need only GCC.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev                        # control/: the only dependency of the pure core
  libyaml-cpp-dev                      # config/: robot and object files
  libcli11-dev                         # firmware/: the dualarm command line
  nlohmann-json3-dev                   # --json summaries
  libspdlog-dev                        # start-up and off-cycle logging
  libgtest-dev libgmock-dev            # tests/
  libbenchmark-dev                     # bench/
  liborocos-kdl-dev                    # bench/: the kinematics anchor
  libopencv-dev libapriltag-dev        # vision/
  rt-tests stress-ng                   # cyclictest and load generation for jitter comparisons
  gnuplot-nox                          # dualarm report / paper: PNG (pngcairo) and SVG plots
  ccache                               # compiler cache (CMake uses it when present; cache outside the clone)
  clang-format                         # .clang-format: scripts/format.sh
)

NO_UPDATE=0
for arg in "$@"; do
  case "$arg" in
    --no-update) NO_UPDATE=1 ;;
    --fuzz) PACKAGES+=(clang libclang-rt-14-dev) ;;  # the fuzz preset (clang-14, libFuzzer)
    *) echo "setup: unknown option '$arg' (usage: scripts/setup.sh [--no-update] [--fuzz])" >&2; exit 2 ;;
  esac
done

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

echo "setup: installing ${missing[*]}"
if [ "$NO_UPDATE" -eq 0 ]; then
  $SUDO apt-get update -qq
fi
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
