#!/usr/bin/env bash
# The MPI farm's scheduling overhead with 1, 2 and 3 ranks (a synthetic evaluation of known cost),
# then the simulation of 16, 64 and 256 workers from a history.csv (default: the tiny test study's,
# run here first if missing).
#   bench/mpi/bench_mpi.sh [history.csv]        after scripts/build.sh (a build with MPI)
# Environment: EVALS (200), COST_MS (50), MODE (sleep | spin); for the simulation CHAINS (the history's
# study's [pareto] chains, 2), OVERHEAD_MS (4, as measured above) and MEAN_S (rescale the history's
# times to this mean, e.g. CPU s per evaluation when it was measured on a loaded machine); the
# simulated plans use the default study's batch sizes.
set -euo pipefail
cd "$(dirname "$0")/../.."
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
evals=${EVALS:-200}
cost=${COST_MS:-50}
mode=${MODE:-sleep}
mpirun_flags=(--oversubscribe)
[ "$(id -u)" -eq 0 ] && mpirun_flags+=(--allow-run-as-root)
echo "# $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, load:$(uptime | sed 's/.*load average//')"
echo "## overhead per evaluation, synthetic evaluation of ${cost} ms (${mode}), ${evals} evaluations"
build/bench/mpi/bench_mpi_farm --evals "$evals" --cost-ms "$cost" --mode "$mode" --slots 1
build/bench/mpi/bench_mpi_farm --evals "$evals" --cost-ms "$cost" --mode "$mode" --slots 2
for np in 2 3; do
  mpirun "${mpirun_flags[@]}" -np "$np" build/bench/mpi/bench_mpi_farm --evals "$evals" \
    --cost-ms "$cost" --mode "$mode" --slots 1
done
mpirun "${mpirun_flags[@]}" -np 2 build/bench/mpi/bench_mpi_farm --evals "$evals" --cost-ms "$cost" \
  --mode "$mode" --slots 2
history=${1:-}
if [ -z "$history" ]; then
  history=results/bench-mpi-tiny/history.csv
  [ -f "$history" ] || build/src/cli/fgscaffold pareto tests/mpi/data/tiny_study.toml --quiet \
    --out results/bench-mpi-tiny
fi
echo "## simulated farm from $history"
build/bench/mpi/simulate_farm "$history" --chains "${CHAINS:-2}" --workers 16,64,256 \
  --overhead-ms "${OVERHEAD_MS:-4}" ${MEAN_S:+--mean-s "$MEAN_S"} --initial 7 --anchor-evals 6 \
  --subproblems 6 --sweep-evals 5 --plan-chains 2
echo "uptime:$(uptime)"
