#!/usr/bin/env bash
# The built-in default job: generate the six paper designs (porosity closure, voxels, STL, pictures),
# then the default Pareto study (60-day poroelastic ingrowth against p99 von Mises, axial + radial
# gradient, Gaussian-process search; resumable: run it again after an interruption).
set -euo pipefail
cd "$(dirname "$0")/.."
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
for d in axial_uniform axial_type1 axial_type2 radial_uniform radial_type1 radial_type2; do
  build/src/cli/fgscaffold generate "designs/$d.toml" --out "results/$d"
done
build/src/cli/fgscaffold pareto designs/studies/femur_poroelastic.toml --out results/femur_poroelastic
echo "results written under results/"
