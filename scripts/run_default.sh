#!/usr/bin/env bash
# The built-in default job: generate the six paper designs (porosity closure, voxels, STL, pictures).
set -euo pipefail
cd "$(dirname "$0")/.."
for d in axial_uniform axial_type1 axial_type2 radial_uniform radial_type1 radial_type2; do
  build/src/cli/fgscaffold generate "designs/$d.toml" --out "results/$d"
done
echo "results written under results/"
