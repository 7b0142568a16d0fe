#!/usr/bin/env bash
# Run bench_bayes (Bayesian optimisation against the epsilon-constraint search, LHS, random sampling
# and NSGA-II on analytic problems) with the machine's load recorded before and after, since the
# wall times it prints depend on it (the hypervolumes do not).
#   bench/search/bench_bayes.sh [bench_bayes options...]     e.g. --seeds 2 --problems zdt1_2
# Needs a Release build in build/ (scripts/build.sh); NSGA-II only if libpagmo-dev was installed
# when build/ was configured. Output: stdout, and results/bench_bayes.txt (not tracked).
set -euo pipefail
cd "$(dirname "$0")/../.."
exe=build/bench/search/bench_bayes
[ -x "$exe" ] || { echo "bench_bayes.sh: $exe not found: run scripts/build.sh first" >&2; exit 2; }
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
mkdir -p results
out=results/bench_bayes.txt
{
  echo "# bench_bayes $*, $(nproc) cores, start: $(uptime)"
  start=$(date +%s)
  "$exe" "$@"
  echo "# end: $(uptime), wall $(( $(date +%s) - start )) s"
} | tee "$out"
