#!/usr/bin/env bash
# Regenerate the paper-reproduction and reduced-horizon study of results/paper/README.md.
#
#   scripts/paper_study.sh            # every run, then the tables and figures
#   scripts/paper_study.sh tables     # only the tables and figures from existing run folders
#
# Binary: $FGS_BIN, else build/src/cli/fgscaffold (build it first: scripts/build.sh).
# Run folders go to $STUDY_DIR (default results/paper-runs, not committed); a run whose result file
# already exists is skipped, so an interrupted study resumes where it stopped. Runs are sequential
# (each one uses every core), except the poroelastic runs (two at a time). On 2 cores the drained part
# takes about 45-60 minutes, the six poroelastic 150-day runs about 45-70 minutes more.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${FGS_BIN:-build/src/cli/fgscaffold}"
S="${STUDY_DIR:-results/paper-runs}"
OUT=results/paper
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
PAPER=(axial_uniform axial_type1 axial_type2 radial_uniform radial_type1 radial_type2)
HORIZON=(axial_mild_type2 axial_monotone radial_mild_type1 axial_mild_type1 round_uniform radial_mild_type2
         axial_type2_linear uniform_small uniform_large gyroid_uniform)
mkdir -p "$S/stress" "$S/eval" "$S/gen" "$S/logs" "$OUT"

design_file() { if [ -f "designs/$1.toml" ]; then echo "designs/$1.toml"; else echo "designs/horizon/$1.toml"; fi; }

if [ "${1:-all}" != "tables" ]; then
  [ -x "$BIN" ] || { echo "no fgscaffold binary at $BIN (set FGS_BIN or build first)" >&2; exit 1; }
  # 1. Day-0 scaffold stress at 0.5 mm FE elements, then mesh convergence (1.0 and 0.4 mm).
  for X in "${PAPER[@]}"; do
    [ -f "$S/stress/$X/stress.json" ] ||
      "$BIN" stress "designs/$X.toml" --element-mm 0.5 --no-vti --out "$S/stress/$X" > "$S/logs/stress_$X.log" 2>&1
  done
  for X in axial_uniform radial_type1; do
    for H in 1.0 0.4; do
      [ -f "$S/stress/${X}_h$H/stress.json" ] ||
        "$BIN" stress "designs/$X.toml" --element-mm "$H" --no-vti --out "$S/stress/${X}_h$H" \
          > "$S/logs/stress_${X}_h$H.log" 2>&1
    done
  done
  # 2-3. 150-day regeneration (1.0 mm FE elements, drained-elastic stimulus, seed 1) of the
  # six paper designs and the extra horizon designs. The progress log (one line a day with the elapsed
  # time of the day loop) is kept: the time per horizon is read from it.
  for X in "${PAPER[@]}" "${HORIZON[@]}"; do
    F=$(design_file "$X")
    if [ "$F" != "designs/$X.toml" ] && [ ! -f "$S/gen/$X/summary.json" ]; then
      "$BIN" generate "$F" --no-stl --no-vti --out "$S/gen/$X" > "$S/logs/gen_$X.log" 2>&1 ||
        { echo "generate $X failed (see $S/logs/gen_$X.log); skipped" >&2; continue; }
    fi
    [ -f "$S/eval/$X/evaluation.json" ] ||
      "$BIN" evaluate "$F" --days 150 --stimulus elastic --out "$S/eval/$X" > "$S/logs/eval_$X.log" 2>&1
  done
  # 4. The six paper designs for 150 days with the poroelastic stimulus (the default; 49 updates of
  # ~5-12 s each). Two at a time on one thread each: the cells' day is single-threaded in part.
  mkdir -p "$S/poro"
  poro_lane() {
    for X in "$@"; do
      [ -f "$S/poro/$X/evaluation.json" ] ||
        "$BIN" evaluate "designs/$X.toml" --days 150 --stimulus poroelastic --threads 1 --out "$S/poro/$X" \
          > "$S/logs/poro_$X.log" 2>&1
    done
  }
  poro_lane axial_type2 axial_type1 radial_type1 &
  poro_lane axial_uniform radial_uniform radial_type2 &
  wait
  # Sensitivity: the public code's engineering shear strain in the octahedral strain (90 days).
  mkdir -p "$S/sens"
  [ -f "$S/sens/axial_uniform_engineering/evaluation.json" ] ||
    "$BIN" evaluate designs/axial_uniform.toml --days 90 --strain engineering --stimulus elastic \
      --out "$S/sens/axial_uniform_engineering" > "$S/logs/sens_axial_uniform_engineering.log" 2>&1
  # Sensitivity: the poroelastic stimulus (with the fluid term) for 30 days (9 FE updates, ~8 min).
  [ -f "$S/sens/axial_type2_poroelastic_d30/evaluation.json" ] ||
    "$BIN" evaluate designs/axial_type2.toml --days 30 --stimulus poroelastic \
      --out "$S/sens/axial_type2_poroelastic_d30" > "$S/logs/sens_axial_type2_poroelastic_d30.log" 2>&1 || true
fi

# Tables (markdown to stdout and CSV under results/paper/) and figures.
T=scripts/horizon_table.py
stress_dirs=()
for X in "${PAPER[@]}"; do stress_dirs+=("$S/stress/$X"); done
for X in axial_uniform radial_type1; do
  for H in 1.0 0.4; do [ -f "$S/stress/${X}_h$H/stress.json" ] && stress_dirs+=("$S/stress/${X}_h$H"); done
done
python3 "$T" stress "${stress_dirs[@]}" --csv "$OUT/stress.csv"
paper_dirs=(); for X in "${PAPER[@]}"; do paper_dirs+=("$S/eval/$X"); done
python3 "$T" ingrowth "${paper_dirs[@]}" --csv "$OUT/ingrowth.csv"
python3 "$T" bands "${paper_dirs[@]}" --csv "$OUT/stimulus_bands.csv"
all_dirs=()
for X in "${PAPER[@]}" "${HORIZON[@]}"; do [ -f "$S/eval/$X/evaluation.json" ] && all_dirs+=("$S/eval/$X"); done
python3 "$T" horizon "${all_dirs[@]}" --logs "$S/logs" --horizons 30,45,60,90,120,150 --csv "$OUT/horizon_ingrowth.csv" \
  --rho-csv "$OUT/horizon_spearman.csv"
for X in axial_type2 radial_type1; do
  for D in 060 150; do cp "$S/eval/$X/tissue_xz_day$D.png" "$OUT/${X}_tissue_xz_day$D.png"; done
done
for X in "${PAPER[@]}"; do
  cp "$S/eval/$X/ingrowth.png" "$OUT/${X}_ingrowth.png"
  cp "$S/eval/$X/evaluation.json" "$OUT/${X}_evaluation.json"
done
for X in "${PAPER[@]}" "${HORIZON[@]}"; do
  [ -f "$S/eval/$X/timeseries.csv" ] && cp "$S/eval/$X/timeseries.csv" "$OUT/${X}_timeseries.csv"
done
[ -f "$S/sens/axial_uniform_engineering/evaluation.json" ] &&
  python3 "$T" ingrowth "$S/eval/axial_uniform" "$S/sens/axial_uniform_engineering" &&
  python3 "$T" bands "$S/eval/axial_uniform" "$S/sens/axial_uniform_engineering" --windows 6-30,31-60,61-90
[ -f "$S/sens/axial_type2_poroelastic_d30/evaluation.json" ] &&
  python3 "$T" ingrowth "$S/eval/axial_type2" "$S/sens/axial_type2_poroelastic_d30" &&
  python3 "$T" bands "$S/eval/axial_type2" "$S/sens/axial_type2_poroelastic_d30" --windows 6-6,6-30
for X in axial_uniform_engineering axial_type2_poroelastic_d30; do
  [ -f "$S/sens/$X/timeseries.csv" ] && cp "$S/sens/$X/timeseries.csv" "$OUT/sens_${X}_timeseries.csv"
done
python3 "$T" curves "${paper_dirs[@]}" --svg "$OUT/ingrowth_paper_designs.svg"
poro_dirs=(); for X in "${PAPER[@]}"; do [ -f "$S/poro/$X/evaluation.json" ] && poro_dirs+=("$S/poro/$X"); done
if [ ${#poro_dirs[@]} -gt 0 ]; then
  echo "poroelastic stimulus:"
  python3 "$T" ingrowth "${poro_dirs[@]}" --csv "$OUT/ingrowth_poroelastic.csv"
  python3 "$T" bands "${poro_dirs[@]}" --csv "$OUT/stimulus_bands_poroelastic.csv"
  python3 "$T" curves "${poro_dirs[@]}" --svg "$OUT/ingrowth_paper_designs_poroelastic.svg"
  for d in "${poro_dirs[@]}"; do
    X=$(basename "$d")
    cp "$d/timeseries.csv" "$OUT/poro_${X}_timeseries.csv"
    cp "$d/evaluation.json" "$OUT/poro_${X}_evaluation.json"
    for D in 060 150; do [ -f "$d/tissue_xz_day$D.png" ] && cp "$d/tissue_xz_day$D.png" "$OUT/poro_${X}_tissue_xz_day$D.png"; done
  done
fi
echo "tables and figures written under $OUT/"
