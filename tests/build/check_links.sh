#!/bin/sh
# BuildGraph: what an executable links, by its dynamic dependencies (ldd). Usage:
#   check_links.sh none PATTERN EXE   EXE needs no library matching PATTERN
#   check_links.sh some PATTERN EXE   EXE needs one (the check's premise: it sees them)
set -eu
want=$1 pattern=$2 exe=$3
libs=$(ldd "$exe") || { echo "ldd failed on $exe"; exit 2; }
found=$(printf '%s\n' "$libs" | grep -E "$pattern" || true)
if [ "$want" = none ] && [ -n "$found" ]; then
  echo "$exe links what it must not ($pattern):"; printf '%s\n' "$found"; exit 1
fi
if [ "$want" = some ] && [ -z "$found" ]; then
  echo "$exe links nothing matching $pattern: the check cannot see a simulator"; exit 1
fi
echo "$exe: $want matching $pattern"
