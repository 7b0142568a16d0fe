#!/usr/bin/env bash
# The paper's tissue-map panels (Figs. 4-5 layout: rows = the three designs of a series, columns =
# days 30/60/90/120/150) on the x-z and y-z sections through pore centres, for the axial and the
# radial series, from six 150-day evaluate runs on the default (poroelastic) model; and its stress
# panels (Figs. 7-8 layout: rows = designs, columns = x-z and y-z mid-planes) from six day-0 stress
# runs at 0.5 mm elements, all on one colour bar (0-120 MPa: the largest p99 of the six is 114 MPa,
# so at most 1 % of any scaffold's volume saturates, and the low stresses of most struts still show).
#
#   scripts/paper_panels.sh          # the twelve runs (a finished run is skipped), then the six panels
#
# Binary: $FGS_BIN, else build/src/cli/fgscaffold. Runs go to $STUDY_DIR/panels (default
# results/paper-runs, not committed); the panels are copied to results/paper/. Two runs at a time on
# one thread each: about 15 minutes on 2 idle cores.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${FGS_BIN:-build/src/cli/fgscaffold}"
S="${STUDY_DIR:-results/paper-runs}/panels"
OUT=results/paper
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
AXIAL=(axial_uniform axial_type1 axial_type2)
RADIAL=(radial_uniform radial_type1 radial_type2)
[ -x "$BIN" ] || { echo "no fgscaffold binary at $BIN (set FGS_BIN or build first)" >&2; exit 1; }
mkdir -p "$S/logs" "$OUT"

run() {
  [ -f "$S/$1/evaluation.json" ] ||
    "$BIN" evaluate "designs/$1.toml" --days 150 --snapshot-days 30,60,90,120,150 --threads 1 --quiet \
      --out "$S/$1" > "$S/logs/$1.log" 2>&1
}
for pair in "axial_uniform axial_type1" "axial_type2 radial_uniform" "radial_type1 radial_type2"; do
  set -- $pair
  run "$1" & run "$2" & wait
done

for series in axial radial; do
  if [ $series = axial ]; then rows=("${AXIAL[@]}"); else rows=("${RADIAL[@]}"); fi
  for plane in xz yz; do
    "$BIN" panel "$S" --rows "$(IFS=,; echo "${rows[*]}")" --plane $plane --quiet \
      --out "$OUT/panel_${series}_${plane}.png"
  done
done

T="${STUDY_DIR:-results/paper-runs}/stress_maps"
mkdir -p "$T/logs"
for X in "${AXIAL[@]}" "${RADIAL[@]}"; do
  [ -f "$T/$X/stress.json" ] ||
    "$BIN" stress "designs/$X.toml" --element-mm 0.5 --colour-max-MPa 120 --no-vti --threads 2 --quiet \
      --out "$T/$X" > "$T/logs/$X.log" 2>&1
done
for series in axial radial; do
  if [ $series = axial ]; then rows=("${AXIAL[@]}"); else rows=("${RADIAL[@]}"); fi
  "$BIN" panel "$T" --kind stress --rows "$(IFS=,; echo "${rows[*]}")" --quiet --out "$OUT/panel_${series}_stress.png"
done
python3 scripts/horizon_table.py stress "${AXIAL[@]/#/$T/}" "${RADIAL[@]/#/$T/}" --csv "$OUT/stress_maps.csv"
echo "panels in $OUT/panel_{axial,radial}_{xz,yz,stress}.png"
