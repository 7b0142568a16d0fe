#!/usr/bin/env bash
# Fresh machine to first results: install packages, build, run the main job on the built-in default
# (generate the six paper designs, then the default Pareto study, into results/).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
scripts/build.sh
scripts/run_default.sh
