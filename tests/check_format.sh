#!/usr/bin/env bash
# Fails when any tracked or new C++ file differs from .clang-format's layout. Run from the source root.
set -euo pipefail
clang_format=${1:-clang-format}
mapfile -t files < <(git ls-files --cached --others --exclude-standard -- '*.cpp' '*.hpp' '*.h' '*.cc' 2>/dev/null ||
                     find . -path ./build -prune -o \( -name '*.cpp' -o -name '*.hpp' \) -print)
((${#files[@]})) || { echo "no C++ files"; exit 0; }
existing=(); for f in "${files[@]}"; do [[ -f $f ]] && existing+=("$f"); done
if ! "$clang_format" --dry-run --Werror "${existing[@]}"; then
  echo "clang-format: the files above need formatting (run: clang-format -i FILE)" >&2
  exit 1
fi
echo "clang-format: ${#existing[@]} files clean"
