#!/usr/bin/env bash
# Configure and build fgscaffold (Release) into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${FGS_JOBS:-$(nproc)}
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$jobs"
