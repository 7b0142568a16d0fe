#!/usr/bin/env bash
# Unstated assumptions of the paper, measured on its six designs (results/paper/README.md, "Cell
# sources", "FE update interval" and "Seed spread"):
#   cells  the two optional MSC sources of the defect's [cells] table, alone and together, and a
#          10 mm periosteal sleeve (callus.overlap_mm), on the three radial designs and axial Type 1
#          at day 60 (the end-face source on all six), and the end-face source at day 150;
#   fe     an FE update every day (the paper) against every 3 days (the default), day 60, six designs,
#          and day 150 for axial Type 2 and radial Type 1;
#   seeds  seeds 2 and 3 beside the seed-1 runs of scripts/paper_panels.sh: the axial designs to day
#          150, the radial ones to day 60;
#   grading the four graded designs cell-graded at a fixed strut ratio (the closure solves the ratio)
#          instead of strut-graded at a fixed cell, to day 150 (the uniform designs are the same
#          lattice either way), and their day-0 stress at 0.5 mm elements;
#   tornado one-at-a-time sensitivity at day 60 of every assumed defect value and cell-source choice,
#          low and high (TORNADO_DESIGNS, default the four graded designs; ~50 s a run);
#   tornado150 the five factors of largest day-60 effect, both levels, to day 150
#          (TORNADO_D150_DESIGNS, default the four graded designs; ~2.5 min a run);
#   fine   0.5 mm FE elements in the day loop (struts and pores resolved by 1-5 elements instead of
#          mixed into 1 mm ones) against the 1 mm default, six designs, day 60 (~10 min a design).
#   horizon the reduced-horizon table on the default model: the six paper designs and the ten of
#          designs/horizon/ to day 150, one after another with their progress logs (the time per
#          horizon is read from them; ~2.5 min a run).
#   ramp   the load ramp's time discretisation: two backward-Euler steps (the model before
#          2026.12.25-2), BDF2 at 2 steps (the default) and at 8 (converged), day 60 on axial Type 1,
#          axial Type 2 and radial Type 1; BDF2 at 3 and 4 steps on axial Type 2; axial Type 2 to day
#          150 with both schemes at 2 steps and BDF2 at 4, the other five paper designs to day 150
#          on the default; writes ramp_scheme_ingrowth.csv and ramp_scheme_bands.csv (~40 minutes).
#
#   between the stimulus on the days between FE updates, extrapolated along the last two updates
#          (the default since model 2026.12.25-3) or held: held every 6 days to day 60, and to day
#          150 every day (the paper), held every 3 days, extrapolated every 3 and every 6 days, on
#          the six designs; writes between_updates_ingrowth.csv (~60 minutes, the every-day runs 30
#          of them).
#   adaptive the adaptive FE interval (--fe-tolerance 0.02 and 0.01, at most 9 days, extrapolated)
#          to day 150 on the six designs, to hold against between_updates_ingrowth.csv; then at
#          MINRES tolerance 1e-5 (day 150 resolved to ~0.1 points): the default and T = 0.01 on the
#          six designs, every 6 days and every day on axial Type 1 and radial uniform; writes
#          adaptive_fe_interval_ingrowth.csv with each run's FE solves (~70 minutes).
#
#   scripts/paper_assumptions.sh [cells|fe|seeds|grading|tornado|tornado150|fine|horizon|ramp|between|adaptive|tables]...   # default: all; finished runs are skipped
#
# Binary: $FGS_BIN, else build/src/cli/fgscaffold. Runs go to $STUDY_DIR/assumptions (default
# results/paper-runs, not committed); the seed-1 defaults are scripts/paper_panels.sh's runs. Each
# run uses 2 threads; all steps take roughly 8-9 hours on 2 idle cores (tornado150 ~1.7 h, tornado
# ~1.1 h, fine ~1 h; the sum of the per-step estimates above).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${FGS_BIN:-build/src/cli/fgscaffold}"
RUNS="${STUDY_DIR:-results/paper-runs}"
S="$RUNS/assumptions"
P="$RUNS/panels"
DEFECT=designs/defects/ovine_femur_30mm.toml
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
[ -x "$BIN" ] || { echo "no fgscaffold binary at $BIN (set FGS_BIN or build first)" >&2; exit 1; }
mkdir -p "$S/defects" "$S/logs"
SIX="axial_uniform axial_type1 axial_type2 radial_uniform radial_type1 radial_type2"
GRADED="axial_type1 axial_type2 radial_type1 radial_type2"  # the uniform designs are the same lattice under either grading

# A copy of the default defect with values changed: each key is table.key (the table's name as in
# its [header], e.g. callus.overlap_mm or materials.marrow.youngs_MPa); its first "key = " line in
# that table gets the value. Every key must occur.
variant() {  # name table.key value [table.key value]...
  local out="$S/defects/$1.toml" tmp
  shift
  cp "$DEFECT" "$out"
  while [ $# -ge 2 ]; do
    tmp="$out.tmp"
    awk -v sec="${1%.*}" -v key="${1##*.}" -v val="$2" '
      /^\[/ { cur = $0; sub(/^\[/, "", cur); sub(/\].*$/, "", cur) }
      !done && cur == sec && index($0, key " = ") == 1 { sub(/= [^ #]+/, "= " val); done = 1 }
      { print }
      END { exit done ? 0 : 1 }' "$out" > "$tmp" || { echo "no key $1 in $DEFECT" >&2; exit 1; }
    mv "$tmp" "$out"
    shift 2
  done
}

run() {  # folder design days defect [flags...]; design: a name in designs/ or a path
  local out="$S/$1" log="$S/logs/${1//\//_}.log" design=$2 days=$3 defect=$4
  shift 4
  [ -f "$design" ] || design="designs/$design.toml"
  [ -f "$out/evaluation.json" ] ||
    "$BIN" evaluate "$design" --defect "$defect" --days "$days" --threads 2 ${QUIET---quiet} \
      --checkpoint-every 0 --snapshot-days "${SNAPSHOTS:-30,$days}" "$@" --out "$out" > "$log" 2>&1
}

cells() {
  variant faces cells.seed_cortical_end_faces true
  variant reservoir cells.marrow_cells_migrate_only true
  variant sleeve10 callus.overlap_mm 10.0
  variant faces_reservoir cells.seed_cortical_end_faces true cells.marrow_cells_migrate_only true
  variant faces_sleeve10 cells.seed_cortical_end_faces true callus.overlap_mm 10.0
  for d in axial_uniform axial_type2; do run "cells_faces/$d" "$d" 60 "$S/defects/faces.toml"; done
  for d in radial_uniform radial_type1 radial_type2 axial_type1; do
    for v in faces reservoir faces_reservoir; do run "cells_${v}/$d" "$d" 60 "$S/defects/$v.toml"; done
    run "cells_faces_d150/$d" "$d" 150 "$S/defects/faces.toml"
  done
  for d in radial_uniform radial_type1; do
    for v in sleeve10 faces_sleeve10; do run "cells_${v}/$d" "$d" 60 "$S/defects/$v.toml"; done
  done
}

fe() {
  for d in $SIX; do
    run "fe_every_day/$d" "$d" 60 "$DEFECT" --fe-every-days 1
  done
  for d in axial_type2 radial_type1; do run "fe_every_day_d150/$d" "$d" 150 "$DEFECT" --fe-every-days 1; done
}

ramp() {
  local dirs=()
  for d in axial_type1 axial_type2 radial_type1; do
    for v in euler:2 bdf2:2 bdf2:8; do
      run "ramp_${v/:/_}/$d" "$d" 60 "$DEFECT" --ramp-scheme "${v%:*}" --ramp-steps "${v#*:}"
      dirs+=("$S/ramp_${v/:/_}/$d")
    done
  done
  for v in bdf2:3 bdf2:4; do
    run "ramp_${v/:/_}/axial_type2" axial_type2 60 "$DEFECT" --ramp-scheme "${v%:*}" --ramp-steps "${v#*:}"
    dirs+=("$S/ramp_${v/:/_}/axial_type2")
  done
  for v in euler:2 bdf2:2 bdf2:4; do
    run "ramp_${v/:/_}_d150/axial_type2" axial_type2 150 "$DEFECT" --ramp-scheme "${v%:*}" --ramp-steps "${v#*:}"
    dirs+=("$S/ramp_${v/:/_}_d150/axial_type2")
  done
  # The other five paper designs to day 150 on the default (the axial and radial orders).
  for d in axial_uniform axial_type1 radial_uniform radial_type1 radial_type2; do
    run "ramp_bdf2_2_d150/$d" "$d" 150 "$DEFECT" --ramp-scheme bdf2 --ramp-steps 2
    dirs+=("$S/ramp_bdf2_2_d150/$d")
  done
  python3 scripts/horizon_table.py ingrowth "${dirs[@]}" --csv results/paper/ramp_scheme_ingrowth.csv
  python3 scripts/horizon_table.py bands "${dirs[@]}" --csv results/paper/ramp_scheme_bands.csv
}

between() {  # every flag explicit, so that the runs do not depend on the defaults of the day
  local dirs=()
  for d in $SIX; do
    run "between_hold_6/$d" "$d" 60 "$DEFECT" --between-updates hold --fe-every-days 6
    dirs+=("$S/between_hold_6/$d")
    for v in hold:1 hold:3 extrapolate:3 extrapolate:6; do
      run "between_${v/:/_}_d150/$d" "$d" 150 "$DEFECT" --between-updates "${v%:*}" --fe-every-days "${v#*:}"
      dirs+=("$S/between_${v/:/_}_d150/$d")
    done
  done
  python3 scripts/horizon_table.py ingrowth "${dirs[@]}" --digits 2 --csv results/paper/between_updates_ingrowth.csv
}

adaptive() {
  local dirs=()
  for d in $SIX; do
    for t in 0.02 0.01; do
      run "adaptive_${t}_d150/$d" "$d" 150 "$DEFECT" --between-updates extrapolate --fe-every-days 3 \
        --fe-tolerance "$t" --fe-max-days 9
      dirs+=("$S/adaptive_${t}_d150/$d")
    done
  done
  local r=minres1e-5
  for d in $SIX; do
    run "${r}_extrapolate_3_d150/$d" "$d" 150 "$DEFECT" --minres-tolerance 1e-5 --between-updates extrapolate --fe-every-days 3
    run "${r}_adaptive_0.01_d150/$d" "$d" 150 "$DEFECT" --minres-tolerance 1e-5 --between-updates extrapolate \
      --fe-every-days 3 --fe-tolerance 0.01 --fe-max-days 9
    dirs+=("$S/${r}_extrapolate_3_d150/$d" "$S/${r}_adaptive_0.01_d150/$d")
  done
  for d in axial_type1 radial_uniform; do
    run "${r}_extrapolate_6_d150/$d" "$d" 150 "$DEFECT" --minres-tolerance 1e-5 --between-updates extrapolate --fe-every-days 6
    run "${r}_every_day_d150/$d" "$d" 150 "$DEFECT" --minres-tolerance 1e-5 --fe-every-days 1
    dirs+=("$S/${r}_extrapolate_6_d150/$d" "$S/${r}_every_day_d150/$d")
  done
  python3 scripts/horizon_table.py ingrowth "${dirs[@]}" --digits 2 --solves \
    --csv results/paper/adaptive_fe_interval_ingrowth.csv
}

seeds() {
  for d in axial_uniform axial_type1 axial_type2; do run "seeds_2_3/$d" "$d" 150 "$DEFECT" --seed 2 --replicates 2; done
  for d in radial_uniform radial_type1 radial_type2; do run "seeds_2_3/$d" "$d" 60 "$DEFECT" --seed 2 --replicates 2; done
}

# A cell-graded copy of designs/<name>.toml: graded cell size at a fixed strut ratio, which the closure
# solves (for the cubic lattice a fixed ratio is a fixed local porosity, so every region is 45 % porous).
cell_graded() {  # name
  local out="$S/designs/$1_cellgraded.toml"
  mkdir -p "$S/designs"
  sed -E -e 's/^grading = "strut"/grading = "cell"/' \
    -e 's/^cell_mm = [0-9.]+.*/strut_ratio = 0.53     # initial guess: the closure solves it/' \
    -e 's/^variable = "cell_size"/variable = "strut_ratio"/' -e "s/^name = \"$1\"/name = \"$1_cellgraded\"/" \
    "designs/$1.toml" > "$out"
  for k in 'grading = "cell"' 'strut_ratio = 0.53' 'variable = "strut_ratio"' "name = \"$1_cellgraded\""; do
    grep -q "^$k" "$out" || { echo "cell_graded: designs/$1.toml has no line for $k" >&2; exit 1; }
  done
}

grading() {
  for d in $GRADED; do
    cell_graded "$d"
    SNAPSHOTS=30,60,90,120,150 run "grading_cell/$d" "$S/designs/${d}_cellgraded.toml" 150 "$DEFECT"
    # Day-0 stress as scripts/paper_panels.sh makes it for the strut-graded designs.
    [ -f "$S/grading_cell_stress/$d/stress.json" ] ||
      "$BIN" stress "$S/designs/${d}_cellgraded.toml" --defect "$DEFECT" --element-mm 0.5 --colour-max-MPa 120 \
        --no-vti --threads 2 --quiet --out "$S/grading_cell_stress/$d" > "$S/logs/grading_cell_stress_$d.log" 2>&1
  done
}

# One-at-a-time sensitivity (tornado) at day 60: each value marked "assumed" in the defect file and
# each cell-source choice of the ABM, at a low and a high level (sources in results/paper/README.md,
# "Sensitivity"), the others at their defaults. "name|low pairs|high pairs" (pairs for variant()).
SOFT="granulation fibrous cartilage immature_bone mature_bone marrow"
soft_porosity() { local v=$1 t out=""; for t in $SOFT; do out+="materials.$t.porosity $v "; done; echo "$out"; }
TORNADO_FACTORS=(
  "segments|bone.distal_segment_mm 15.0 bone.proximal_segment_mm 15.0|bone.distal_segment_mm 30.0 bone.proximal_segment_mm 30.0"
  "callus_thickness|callus.thickness_mm 1.0|callus.thickness_mm 3.0"
  "periosteal_sleeve|callus.overlap_mm 2.5|callus.overlap_mm 10.0"
  "plate_thickness|plate.thickness_mm 3.0|plate.thickness_mm 5.0"
  "plate_gap|plate.gap_mm 0.5|plate.gap_mm 2.0"
  "soft_porosity|$(soft_porosity 0.7)|$(soft_porosity 0.9)"
  "cortical_porosity|materials.cortical_bone.porosity 0.02|materials.cortical_bone.porosity 0.08"
  "marrow_modulus|materials.marrow.youngs_MPa 1.0|materials.marrow.youngs_MPa 4.0"
  "marrow_seed_depth|cells.marrow_seed_depth_mm 1.0|cells.marrow_seed_depth_mm 4.0"
  "seed_layer_spacing|cells.seed_layer_spacing 2|cells.seed_layer_spacing 4"
)

tornado() {  # designs: $TORNADO_DESIGNS (default the four graded designs)
  local d f name low high
  for f in "${TORNADO_FACTORS[@]}"; do
    IFS='|' read -r name low high <<< "$f"
    # shellcheck disable=SC2086  # the pairs are words
    variant "tornado_${name}_low" $low
    # shellcheck disable=SC2086
    variant "tornado_${name}_high" $high
  done
  for d in ${TORNADO_DESIGNS:-$GRADED}; do
    for f in "${TORNADO_FACTORS[@]}"; do
      name=${f%%|*}
      for level in low high; do
        run "tornado/${name}_$level/$d" "$d" 60 "$S/defects/tornado_${name}_$level.toml"
      done
    done
  done
}

# Day 150 for the five factors with the largest day-60 change on any design (read from the committed
# tornado_day60.csv), both levels, on $TORNADO_D150_DESIGNS (default the four graded designs).
tornado150() {
  local d name level top
  top=$(python3 -c '
import csv, sys
best = {}
for r in csv.DictReader(open(sys.argv[1])):
    best[r["factor"]] = max(best.get(r["factor"], 0.0), float(r["largest |change|"]))
print(" ".join(sorted(best, key=lambda f: -best[f])[:5]))' results/paper/tornado_day60.csv)
  for d in ${TORNADO_D150_DESIGNS:-$GRADED}; do
    for name in $top; do
      for level in low high; do
        [ -f "$S/defects/tornado_${name}_$level.toml" ] || { echo "run the tornado step first" >&2; exit 1; }
        run "tornado_d150/${name}_$level/$d" "$d" 150 "$S/defects/tornado_${name}_$level.toml"
      done
    done
  done
}

fine() {
  for d in $SIX; do
    run "fe_0.5mm/$d" "$d" 60 "$DEFECT" --element-mm 0.5
  done
}

horizon_files() { for d in $SIX; do echo "designs/$d.toml"; done; ls designs/horizon/*.toml; }

horizon() {  # not quiet: the progress lines in logs/horizon_<design>.log time each horizon
  local f
  for f in $(horizon_files); do QUIET= SNAPSHOTS=60,150 run "horizon/$(basename "$f" .toml)" "$f" 150 "$DEFECT"; done
}

# The tornado figure of the graded designs that have runs under $S/<folder>, at <day>.
tornado_table() {  # folder day
  local d designs=()
  for d in $GRADED; do
    compgen -G "$S/$1/*/$d/evaluation.json" > /dev/null && designs+=("$d")
  done
  [ ${#designs[@]} -eq 0 ] || python3 scripts/horizon_table.py tornado "$S/$1" --base "$P" --day "$2" \
    --designs "$(IFS=,; echo "${designs[*]}")" --csv "results/paper/tornado_day$2.csv" --svg "results/paper/tornado_day$2.svg"
}

tables() {
  local T=scripts/horizon_table.py OUT=results/paper
  local radial=(radial_uniform radial_type1 radial_type2 axial_type1 axial_uniform axial_type2)
  local dirs=()
  for d in "${radial[@]}"; do
    dirs+=("$P/$d")
    for v in faces reservoir faces_reservoir sleeve10 faces_sleeve10; do
      [ -d "$S/cells_$v/$d" ] && dirs+=("$S/cells_$v/$d")
    done
    [ -d "$S/cells_faces_d150/$d" ] && dirs+=("$S/cells_faces_d150/$d")
  done
  python3 "$T" rings "${dirs[@]}" --csv "$OUT/cell_sources_rings.csv"
  local fe=() all=()
  for d in $SIX; do
    fe+=("$P/$d" "$S/fe_every_day/$d")
    [ -d "$S/fe_every_day_d150/$d" ] && fe+=("$S/fe_every_day_d150/$d")
    all+=("$P/$d" "$S/seeds_2_3/$d")
  done
  python3 "$T" ingrowth "${fe[@]}" --csv "$OUT/fe_interval_ingrowth.csv"
  local fine=()
  for d in $SIX; do
    [ -d "$S/fe_0.5mm/$d" ] && fine+=("$P/$d" "$S/fe_0.5mm/$d")
  done
  [ ${#fine[@]} -eq 0 ] || python3 "$T" ingrowth "${fine[@]}" --csv "$OUT/fe_element_ingrowth.csv"
  tornado_table tornado 60
  tornado_table tornado_d150 150
  python3 "$T" seeds "${all[@]}" --csv "$OUT/seed_spread.csv"
  local hz=()
  for f in $(horizon_files); do
    d=$(basename "$f" .toml)
    [ -f "$S/horizon/$d/evaluation.json" ] && hz+=("$S/horizon/$d")
  done
  [ ${#hz[@]} -eq 0 ] || python3 "$T" horizon "${hz[@]}" --logs "$S/logs" --log-name "horizon_{design}.log" \
    --horizons 30,45,60,90,120,150 --csv "$OUT/horizon_ingrowth_poroelastic.csv" --rho-csv "$OUT/horizon_spearman_poroelastic.csv"
  local gr=() gr_radial=()
  for d in $SIX; do
    gr+=("$P/$d")
    [ -d "$S/grading_cell/$d" ] && gr+=("$S/grading_cell/$d")
  done
  for d in radial_uniform radial_type1 radial_type2; do
    gr_radial+=("$P/$d")
    [ -d "$S/grading_cell/$d" ] && gr_radial+=("$S/grading_cell/$d")
  done
  python3 "$T" ingrowth "${gr[@]}" --csv "$OUT/grading_ingrowth.csv"
  python3 "$T" rings "${gr_radial[@]}" --csv "$OUT/grading_rings.csv"
  local st=()
  for d in $SIX; do
    st+=("$RUNS/stress_maps/$d")
    [ -d "$S/grading_cell_stress/$d" ] && st+=("$S/grading_cell_stress/$d")
  done
  python3 "$T" stress "${st[@]}" --csv "$OUT/grading_stress.csv"
  # Tissue maps of the cell-graded series in the paper's layout (uniform: the same lattice either way).
  local G="$S/grading_cell_series"
  if [ -d "$S/grading_cell/radial_type2" ]; then
    mkdir -p "$G"
    for d in axial_uniform radial_uniform; do ln -sfn "$(realpath "$P/$d")" "$G/$d"; done
    for d in $GRADED; do ln -sfn "$(realpath "$S/grading_cell/$d")" "$G/$d"; done
    "$BIN" panel "$G" --rows axial_uniform,axial_type1,axial_type2 --plane xz --quiet \
      --out "$OUT/panel_axial_cellgraded_xz.png"
    "$BIN" panel "$G" --rows radial_uniform,radial_type1,radial_type2 --plane xz --quiet \
      --out "$OUT/panel_radial_cellgraded_xz.png"
  fi
}

[ $# -gt 0 ] || set -- cells fe seeds grading tornado tornado150 fine horizon ramp between adaptive tables
for step in "$@"; do
  case $step in
    cells|fe|seeds|grading|tornado|tornado150|fine|horizon|ramp|between|adaptive|tables) "$step" ;;
    *) echo "unknown step $step (cells, fe, seeds, grading, tornado, tornado150, fine, horizon, ramp, between, adaptive, tables)" >&2; exit 2 ;;
  esac
done
