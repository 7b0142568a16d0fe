#!/usr/bin/env bash
# Build the libFuzzer targets of the input readers with clang (AddressSanitizer + UBSan) into
# build-fuzz/ and run each for a bounded time; exit status 1 if any target crashes, leaks or finds
# a failed check (its input is then under build-fuzz/crashes/<target>/: copy it into
# tests/fuzz/regressions/<target>/ once fixed, so that the normal suite replays it).
#
#   scripts/fuzz.sh                 every target, 60 s each
#   FGS_FUZZ_SECONDS=600 scripts/fuzz.sh design study
#
# Needs clang, libclang-rt-14-dev and libomp-dev (Debian 12) besides the project's own packages.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FGS_FUZZ_SECONDS:-60}
jobs=${FGS_JOBS:-$(nproc)}
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(design defect study cache_line checkpoint)

CXX=${FGS_FUZZ_CXX:-clang++} cmake -S tests/fuzz -B build-fuzz >/dev/null
cmake --build build-fuzz -j"$jobs" --target "${targets[@]/#/fuzz_}"

status=0
for t in "${targets[@]}"; do
  work=build-fuzz/corpus/$t            # grows from the seeds; the seeds in the repository stay as they are
  crashes=build-fuzz/crashes/$t
  mkdir -p "$work" "$crashes"
  echo "== fuzz_$t: ${seconds} s"
  # The study reader loads the designs a study names, relative to designs/studies.
  if ! ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 OMP_NUM_THREADS=1 \
      "build-fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 -max_len=65536 \
      -artifact_prefix="$crashes/" -print_final_stats=1 "$work" "tests/fuzz/corpus/$t" \
      > "build-fuzz/fuzz_$t.log" 2>&1; then
    echo "fuzz_$t FAILED (log: build-fuzz/fuzz_$t.log, input: $(ls "$crashes" | head -1))"
    tail -40 "build-fuzz/fuzz_$t.log"
    status=1
  else
    grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb" "build-fuzz/fuzz_$t.log" | tr '\n' ' '
    echo
  fi
done
exit $status
