#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ (clang, ASan + UBSan) into build-fuzz/, runs every input of their
# committed corpus once (fuzz/corpus/<name>/: seeds and every crash found so far, as regression cases) plus
# the hostile inputs too big to commit (generated here), then fuzzes each target for a bounded time.
#   scripts/fuzz.sh                   regression inputs, then 30 s of fuzzing per target
#   scripts/fuzz.sh --seconds 600     fuzz longer
#   scripts/fuzz.sh --seconds 0       regression inputs only
# A crash, a sanitizer report, an input slower than 10 s or a process above 2 GB fails, naming the reproducer;
# keep it by copying it into fuzz/corpus/<name>/ once the bug is fixed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=30
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=${2:?--seconds needs a number}; shift 2 ;;
    *) echo "fuzz.sh: unknown option '$1' (--seconds N)" >&2; exit 2 ;;
  esac
done
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "fuzz.sh: --seconds must be a whole number, got '$seconds'" >&2; exit 2; }
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (Debian packages clang, libclang-rt-14-dev)" >&2; exit 2; }
build=${ANDP_FUZZ_BUILD_DIR:-$root/build-fuzz}
jobs=${ANDP_JOBS:-$(nproc)}
targets=(demo_csv model_json thresholds)
launcher=()
if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

t0=$(date +%s)
# The configuration is the fuzz preset of CMakePresets.json.
(cd "$root" && cmake --preset fuzz -B "$build" "${launcher[@]}" >/dev/null)
cmake --build "$build" -j "$jobs" --target fuzzers
echo "fuzz: build in $(($(date +%s) - t0)) s"

# Hostile inputs too big for the repository (the committed corpus stays small): regenerated on every run.
gen="$build/generated"
rm -rf "$gen"
mkdir -p "$gen"/{demo_csv,model_json,thresholds}
python3 - "$gen" <<'PY'
import sys
gen = sys.argv[1]
def write(path, text):
    with open(f"{gen}/{path}", "w") as f:
        f.write(text)
# A header of 100000 columns; a 5 MB field in a row and in the header.
write("demo_csv/columns_100000.csv", "demo,t," + ",".join(f"x{i}" for i in range(100000)) + "\n1,0,0\n1,1,1\n")
write("demo_csv/field_5mb.csv", "demo,t,x\n1,0,0\n1,1," + "1" * 5_000_000 + "\n")
write("demo_csv/name_5mb.csv", "demo,t," + "x" * 5_000_000 + "\n1,0,0\n1,1,1\n")
# JSON nested 100000 and 1000000 deep: in a model's "provenance", and bare.
for n in (100_000, 1_000_000):
    deep = "[" * n + "]" * n
    write(f"model_json/provenance_deep_{n}.json",
          '{"format": "andp-model", "version": 1, "provenance": ' + deep + "}")
    write(f"model_json/deep_{n}.json", deep)
    write(f"thresholds/deep_{n}.json", '{"demo": {"m": ' + '{"a": ' * n + "1" + "}" * n + "}}")
write("model_json/string_5mb.json", '{"format": "andp-model", "version": 1, "kind": "' + "a" * 5_000_000 + '"}')
write("thresholds/key_5mb.json", '{"demo": {"' + "m" * 5_000_000 + '": {"minimum": 1}}}')
PY

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
limits=(-rss_limit_mb=2048 -timeout=10)
status=0
for name in "${targets[@]}"; do
  exe="$build/bin/fuzz_$name"
  corpus="$root/fuzz/corpus/$name"
  [ -d "$corpus" ] || { echo "fuzz: no corpus $corpus" >&2; exit 2; }
  mapfile -t inputs < <(find "$corpus" "$gen/$name" -type f | sort)
  t1=$(date +%s)
  log="$build/fuzz_$name.regression.log"
  # Given files, libFuzzer runs each once and stops at the first crash, naming it on a "Running:" line.
  if "$exe" "${limits[@]}" "${inputs[@]}" >"$log" 2>&1; then
    echo "fuzz: $name: ${#inputs[@]} corpus inputs ok in $(($(date +%s) - t1)) s"
  else
    echo "fuzz: $name: FAILED on a corpus input: $(grep -a '^Running:' "$log" | tail -1 | cut -d' ' -f2-)"
    tail -40 "$log"
    status=1
    continue
  fi
  [ "$seconds" -gt 0 ] || continue
  # New inputs go to build-fuzz/, never into the committed corpus; the big generated ones are not mutated.
  work="$build/corpus/$name"
  artifacts="$build/artifacts/$name/"
  mkdir -p "$work" "$artifacts"
  log="$build/fuzz_$name.log"
  dict=()  # the format's keywords, which random mutation rarely spells
  [ -f "$root/fuzz/$name.dict" ] && dict=(-dict="$root/fuzz/$name.dict")
  if "$exe" "${limits[@]}" "${dict[@]}" -max_total_time="$seconds" -max_len=65536 -print_final_stats=1 \
    -artifact_prefix="$artifacts" "$work" "$corpus" >"$log" 2>&1; then
    echo "fuzz: $name: $(grep -ao 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') inputs in ${seconds} s, no finding"
  else
    echo "fuzz: $name: FINDING; reproducer: $(grep -ao "Test unit written to .*" "$log" | tail -1 | cut -d' ' -f5-)"
    tail -60 "$log"
    echo "fuzz: reproduce with: $exe <reproducer>; once fixed, copy it into fuzz/corpus/$name/"
    status=1
  fi
done
exit $status
