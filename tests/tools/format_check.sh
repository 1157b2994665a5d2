#!/usr/bin/env bash
# The tree stays formatted: every tracked C++ file is what `clang-format` (the repository's
# .clang-format) makes of it. Usage: format_check.sh CLANG_FORMAT SOURCE_DIR
# Fix with: git ls-files '*.h' '*.hpp' '*.cpp' | xargs clang-format -i
set -uo pipefail
CF=$1
SRC=$2
cd "$SRC" || exit 1
if [ -d .git ] || git rev-parse --git-dir > /dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.h' '*.hpp' '*.cpp')
else
  mapfile -t files < <(find pcl_spnerf apps tests examples bench fuzz -name '*.h' -o -name '*.hpp' -o -name '*.cpp' | sort)
fi
[ ${#files[@]} -gt 0 ] || { echo "format_check: no C++ files found under $SRC"; exit 1; }
bad=()
for f in "${files[@]}"; do
  "$CF" --style=file "$f" | cmp -s - "$f" || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "format_check: ${#bad[@]} of ${#files[@]} files are not clang-formatted ($("$CF" --version)):"
  printf '  %s\n' "${bad[@]}"
  exit 1
fi
echo "format_check: all ${#files[@]} C++ files formatted ($("$CF" --version))"
