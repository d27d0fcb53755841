#!/usr/bin/env bash
# Formats the tracked C++ files (*.cpp, *.hpp) with clang-format and the repository's .clang-format.
# Usage: scripts/format.sh [--check] [FILE...]
#   (default)  rewrite the files in place
#   --check    change nothing; list the files that differ from the style and exit 1 if any do
#   FILE...    only these files (default: every tracked *.cpp and *.hpp)
# CLANG_FORMAT names the binary (default: clang-format; the tree is tuned for clang-format 14).
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { sed -n '2,7s/^# \{0,1\}//p' "$0"; }

check=0
files=()
for arg in "$@"; do
  case "$arg" in
    --check) check=1 ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "format: unknown option '$arg'" >&2; usage >&2; exit 2 ;;
    *) files+=("$arg") ;;
  esac
done

cf="${CLANG_FORMAT:-clang-format}"
command -v "$cf" >/dev/null || { echo "format: $cf not found (scripts/setup.sh installs it)" >&2; exit 2; }
if [ ${#files[@]} -eq 0 ]; then
  mapfile -t files < <(git ls-files -- '*.cpp' '*.hpp')
fi

if [ "$check" -eq 0 ]; then
  printf '%s\0' "${files[@]}" | xargs -0 -n 16 "$cf" -i --style=file
  exit 0
fi

differ=0
for f in "${files[@]}"; do
  if ! "$cf" --style=file "$f" | cmp -s - "$f"; then
    echo "$f"
    differ=$((differ + 1))
  fi
done
if [ "$differ" -gt 0 ]; then
  echo "format: $differ of ${#files[@]} files differ from .clang-format (scripts/format.sh rewrites them)" >&2
  exit 1
fi
echo "format: ${#files[@]} files match .clang-format"
