#!/usr/bin/env bash
# Fails when a C++ file of ours differs from clang-format's output (.clang-format at the root).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
mapfile -t files < <(git ls-files '*.cpp' '*.h' 2>/dev/null || find src include test -name '*.cpp' -o -name '*.h')
bad=()
for f in "${files[@]}"; do
  [ -f "$f" ] || continue
  if ! clang-format --style=file "$f" | cmp -s - "$f"; then bad+=("$f"); fi
done
if ((${#bad[@]})); then
  echo "check_format: these files need clang-format -i: ${bad[*]}" >&2
  exit 1
fi
echo "check_format: ${#files[@]} files formatted"
