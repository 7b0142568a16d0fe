#!/usr/bin/env bash
# Install dependencies if needed, build, and run the whole test suite through CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
scripts/build.sh
cd build
# Spin-waiting OpenMP threads stall badly when the cores are shared; tests never need it.
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
ctest --output-on-failure -j"${FGS_JOBS:-$(nproc)}" --timeout 600
cd ..
# The readers' libFuzzer targets, each for a bounded time (FGS_FUZZ_SECONDS, default 60 s; 0 skips).
# A new finding is printed with its input (kept under build-fuzz/crashes/) and fails this script only
# with FGS_FUZZ_STRICT=1: fuzzing is random, and its findings become regression inputs that the
# suite above replays (FuzzReplay.*) once fixed.
if [ "${FGS_FUZZ_SECONDS:-60}" != 0 ]; then
  if ! scripts/fuzz.sh; then
    echo "test.sh: the fuzz targets found an input to fix (see above)"
    if [ "${FGS_FUZZ_STRICT:-0}" = 1 ]; then exit 1; fi
  fi
fi
