#!/usr/bin/env bash
# Build and run every benchmark; raw output goes to bench/results/latest.txt (one section per bench).
#   scripts/bench.sh            generate, elastic FE (synthetic and real model, 1.0 and 0.5 mm), ABM, search,
#                               60-day evaluation
#   scripts/bench.sh --full     also the 150-day evaluation of a paper design
# Timings are only comparable within one run on one machine: each bench reports ratios against a
# baseline measured in the same run (Jacobi-PCG for the FE solver, sampling for the search).
set -euo pipefail
cd "$(dirname "$0")/.."
full=0
[ "${1:-}" = "--full" ] && full=1
scripts/install_deps.sh
scripts/build.sh
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
mkdir -p bench/results
out=bench/results/latest.txt
{
  echo "# fgscaffold benchmarks, $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores"
  echo "## generate: close + voxelise each paper design at 0.1 mm"
  build/bench/generate/bench_generate --threads 2 --repeat 3
  echo "## elastic FE: multigrid vs Jacobi PCG, synthetic plated model"
  build/bench/fem/bench_elastic --h 1.0,0.5 --threads 2
  echo "## elastic FE, real defect model: multigrid (V, W) vs Jacobi PCG, 1.0 and 0.5 mm"
  build/bench/fem/bench_defect --h 1.0,0.5 --threads 2 --baseline --wcycle --jacobi-max 20000
  echo "## ABM: 60 days on the defect lattice (cells only, fixed stimulus)"
  build/bench/abm/bench_abm_defect designs/axial_uniform.toml designs/defects/ovine_femur_30mm.toml 60 10
  echo "## search: epsilon-constraint vs random / LHS at equal budget"
  build/bench/search/bench_search
  if [ $full = 1 ]; then
    echo "## evaluate: 60- and 150-day evaluations of axial Type 2 (time split, peak RSS)"
    bench/evaluate/bench_evaluate.sh designs/axial_type2.toml elastic 60 150
    bench/evaluate/bench_evaluate.sh designs/axial_type2.toml poroelastic 60 150
  else
    echo "## evaluate: 60-day evaluation of axial Type 2 (time split, peak RSS)"
    bench/evaluate/bench_evaluate.sh designs/axial_type2.toml elastic 60
  fi
} | tee "$out"
echo "written $out"
