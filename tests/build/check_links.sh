#!/bin/sh
# BuildGraph: what an executable links. Usage:
#   check_links.sh none PATTERN EXE     EXE needs no shared library matching PATTERN (ldd)
#   check_links.sh some PATTERN EXE     EXE needs one (the check's premise: it sees them)
#   check_links.sh nosym PATTERN EXE    EXE defines no symbol matching PATTERN (nm -C): the
#                                       static libraries' code it holds
#   check_links.sh sym PATTERN EXE      EXE defines one (the premise)
set -eu
want=$1 pattern=$2 exe=$3
case $want in
  none|some) found=$(ldd "$exe" | grep -E "$pattern" || true) ;;
  nosym|sym) syms=$(nm -C --defined-only "$exe") || { echo "nm failed on $exe"; exit 2; }
             found=$(printf '%s\n' "$syms" | grep -E "$pattern" | head -20 || true) ;;
  *) echo "check_links.sh: unknown check '$want'"; exit 2 ;;
esac
if { [ "$want" = none ] || [ "$want" = nosym ]; } && [ -n "$found" ]; then
  echo "$exe holds what it must not ($pattern):"; printf '%s\n' "$found"; exit 1
fi
if { [ "$want" = some ] || [ "$want" = sym ]; } && [ -z "$found" ]; then
  echo "$exe holds nothing matching $pattern: the check cannot see a simulator"; exit 1
fi
echo "$exe: $want matching $pattern"
