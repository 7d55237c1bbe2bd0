#!/usr/bin/env bash
# Every tracked C++ file follows .clang-format (clang-format 14, Debian 12's).
# Usage: scripts/check_format.sh [--fix]   (--fix rewrites the files that differ)
# Exits 1 naming the files that differ; 2 when clang-format is missing.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cf="$(command -v clang-format-14 || command -v clang-format || true)"
if [ -z "$cf" ]; then
  echo "check_format: clang-format not found (scripts/setup.sh installs the clang-format package)" >&2
  exit 2
fi
cd "$root" || exit 2
mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.hpp' 2>/dev/null || find clouds perception drivers grasp viewer tests -name '*.cpp' -o -name '*.h' -o -name '*.hpp')
if [ "${1:-}" = --fix ]; then
  "$cf" -i "${files[@]}"
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  "$cf" --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ "${#bad[@]}" -gt 0 ]; then
  printf 'check_format: %s differs from .clang-format\n' "${bad[@]}"
  echo "check_format: ${#bad[@]} of ${#files[@]} files; scripts/check_format.sh --fix rewrites them"
  exit 1
fi
echo "check_format: ${#files[@]} files follow .clang-format"
