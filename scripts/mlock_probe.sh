#!/usr/bin/env bash
# What a real-time dualarm process locks (docs/realtime.md, "What the robot process locks").
# Measures, on this host: the VmLck / VmRSS of `dualarm jitter` (the same binary, libraries and
# mlockall(MCL_CURRENT|MCL_FUTURE) as `dualarm run`) and its locked memory per library group
# (from /proc/PID/smaps), and two probes that only link libraries and call mlockall: the
# firmware's OpenCV modules without videoio and imgcodecs, and with them.
# Usage: scripts/mlock_probe.sh [BIN]   (BIN default build/release/bin/dualarm; run as root)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--help" ] || [ "${1:-}" = "-h" ]; then sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'; exit 0; fi
BIN=${1:-build/release/bin/dualarm}
[ -x "$BIN" ] || { echo "mlock_probe: $BIN is not built" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$BIN" jitter --period-us 2000 --duration-s 4 --priority 80 > "$work/jitter.out" 2>&1 &
pid=$!
sleep 2
echo "== dualarm jitter (pid $pid): $(grep -E 'VmLck' /proc/$pid/status | tr -s ' \t' ' '), $(grep -E 'VmRSS' /proc/$pid/status | tr -s ' \t' ' '), $(awk '$6 ~ /^\// {print $6}' /proc/$pid/maps | sort -u | grep -c '\.so') shared objects mapped"
python3 - "$pid" <<'PY'
import collections, re, sys
tot, cur = collections.Counter(), None
for line in open(f"/proc/{sys.argv[1]}/smaps"):
    if re.match(r"^[0-9a-f]+-[0-9a-f]+ ", line):
        parts = line.split()
        cur = parts[5] if len(parts) > 5 else "[anon]"
    elif line.startswith("Locked:"):
        tot[cur] += int(line.split()[1])
groups = collections.Counter()
for k, v in tot.items():
    name = k.split("/")[-1]
    if not k.startswith("/"): g = "anonymous (heap, stacks, the telemetry ring)"
    elif name == "dualarm": g = "the dualarm binary (all of its code, the tools' included)"
    elif "opencv" in name: g = "OpenCV"
    else: g = "other shared libraries"
    groups[g] += v
for g, v in groups.most_common(): print(f"   {v / 1024:7.1f} MB  {g}")
print("   largest:", ", ".join(f"{k.split('/')[-1]} {v / 1024:.1f} MB" for k, v in tot.most_common(6)))
PY
wait "$pid" || true
cat > "$work/probe.cpp" <<'CPP'
#include <sys/mman.h>
#include <cstdio>
#include <fstream>
#include <string>
int main() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) { std::perror("mlockall"); return 1; }
  std::ifstream f("/proc/self/status");
  for (std::string l; std::getline(f, l);)
    if (l.rfind("VmLck", 0) == 0) std::printf("%s\n", l.c_str());
}
CPP
libs_min="-lopencv_core -lopencv_imgproc -lopencv_calib3d -lapriltag -lyaml-cpp"
g++ -O2 "$work/probe.cpp" -o "$work/min" -Wl,--no-as-needed $libs_min
g++ -O2 "$work/probe.cpp" -o "$work/vio" -Wl,--no-as-needed $libs_min -lopencv_videoio -lopencv_imgcodecs
echo "== probe, core + imgproc + calib3d + apriltag + yaml-cpp ($(ldd "$work/min" | grep -c '=>') libraries): $("$work/min" | tr -s ' \t' ' ')"
echo "== probe, the same + videoio + imgcodecs ($(ldd "$work/vio" | grep -c '=>') libraries): $("$work/vio" | tr -s ' \t' ' ')"
