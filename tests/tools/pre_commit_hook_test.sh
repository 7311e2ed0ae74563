#!/usr/bin/env bash
# scripts/hooks/pre-commit in a scratch repository: a staged file clang-format would change is refused and
# named, a clean one passes, and the staged content counts (not the working tree's).
#   pre_commit_hook_test.sh SOURCE_DIR
set -euo pipefail
src="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
git init -q .
git config user.email test@example.com
git config user.name test
cp "$src/.clang-format" .
hook="$src/scripts/hooks/pre-commit"
printf 'int f(int a){return a+1;}\n' >bad.cpp
git add bad.cpp
if "$hook" 2>err.txt; then echo "FAIL: an unformatted staged file was accepted" >&2; exit 1; fi
grep -q "bad.cpp" err.txt || { cat err.txt; echo "FAIL: the refusal does not name the file" >&2; exit 1; }
clang-format bad.cpp >good.cpp
git rm -q --cached bad.cpp
git add good.cpp
"$hook" || { echo "FAIL: a clang-format clean file was refused" >&2; exit 1; }
# A clean working tree over an unformatted staged version: the staged one is checked.
printf 'int g(int a){return a;}\n' >good.cpp
git add good.cpp
clang-format -i good.cpp
if "$hook" 2>/dev/null; then echo "FAIL: the hook read the working tree, not the index" >&2; exit 1; fi
echo "pre-commit hook: refuses and names unformatted staged files, passes clean ones"
