#!/usr/bin/env bash
# Cost of full evaluations, two builds against each other in one run on one machine: each design and
# horizon is evaluated by the baseline binary and by the new one, alternately (base, new; then new, base
# on the next repeat), so both meet the same load. Per run: wall and CPU time, the split from
# evaluation.json's timing_s, peak RSS (/usr/bin/time), the ingrowth at the horizon and the load
# average just before; per design and horizon the base/new ratio of the medians, and whether the two
# builds gave the same ingrowth on every day and the same timeseries.csv (every column).
#   bench/evaluate/bench_evaluate.sh BASE_EXE NEW_EXE [options]
#     --designs LIST     comma-separated design files (default designs/axial_type2.toml,designs/radial_type1.toml)
#     --days LIST        horizons (default 60,150)
#     --stimulus S       poroelastic (default) or elastic
#     --repeat N         runs of each build per design and horizon (default 1)
#     --checkpoint-every N   as `fgscaffold evaluate` (default 10, its default)
#     --threads N        (default 2)
#   bench/evaluate/bench_evaluate.sh /path/to/base/fgscaffold build/src/cli/fgscaffold --days 60
# Needs /usr/bin/time (scripts/install_deps.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ $# -lt 2 ]; then
  sed -n '2,16p' "$0" >&2
  exit 2
fi
base_exe=$1
new_exe=$2
shift 2
designs=designs/axial_type2.toml,designs/radial_type1.toml
horizons=60,150
stimulus=poroelastic
repeat=1
every=10
threads=2
while [ $# -gt 0 ]; do
  case $1 in
    --designs) designs=$2; shift 2 ;;
    --days) horizons=$2; shift 2 ;;
    --stimulus) stimulus=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --checkpoint-every) every=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    *) echo "bench_evaluate: unknown option $1" >&2; exit 2 ;;
  esac
done
for exe in "$base_exe" "$new_exe"; do
  [ -x "$exe" ] || { echo "bench_evaluate: $exe is not an executable" >&2; exit 2; }
done
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Value of "key": number in the timing_s block of an evaluation.json.
timing() { sed -n '/"timing_s"/,/}/p' "$1" | grep "\"$2\"" | sed 's/.*: *\([0-9.eE+-]*\).*/\1/'; }
# Day and ingrowth columns of a timeseries.csv.
ingrowth_days() { awk -F, 'NR > 1 { print $1, $3 }' "$1"; }

echo "# evaluate bench: stimulus $stimulus, $threads threads, $(nproc) cores, checkpoints every $every days"
# Wall times differ between machines of the same core count (2026-12-25: the same builds 1.0-1.4x apart
# on two 2-core machines), so the processor goes with every result.
echo "# processor: $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | sort | uniq -c | sed 's/^ *//')"
echo "# base: $base_exe"
echo "# new:  $new_exe"
printf "%-22s %5s %4s %8s %8s %8s %7s %7s %7s %7s %7s %9s %10s %s\n" design days exe wall_s cpu_s case_s day0_s \
  fe_s abm_s io_s solves peak_MiB ingrowth load_before
IFS=, read -ra dlist <<< "$designs"
IFS=, read -ra hlist <<< "$horizons"
summary=()
for design in "${dlist[@]}"; do
  name=$(basename "$design" .toml)
  for days in "${hlist[@]}"; do
    declare -A walls=([base]="" [new]="")
    for ((r = 0; r < repeat; r++)); do
      order=(base new)
      (( r % 2 == 1 )) && order=(new base)
      for which in "${order[@]}"; do
        exe=$base_exe
        [ "$which" = new ] && exe=$new_exe
        out="$tmp/$name-$days-$which-$r"
        load=$(cut -d' ' -f1 /proc/loadavg)
        /usr/bin/time -f "%M %e %U %S" -o "$tmp/time" "$exe" evaluate "$design" --days "$days" \
          --stimulus "$stimulus" --threads "$threads" --quiet --checkpoint-every "$every" --out "$out" >/dev/null
        read -r rss_kb wall_s user_s sys_s < "$tmp/time"
        json="$out/evaluation.json"
        solves=$(grep '"fe_solves"' "$json" | sed 's/.*: *\([0-9]*\).*/\1/')
        ing=$(awk -F, -v d="$days" 'NR > 1 && $1 == d { print $3 }' "$out/timeseries.csv")
        printf "%-22s %5s %4s %8.1f %8.1f %8.1f %7.1f %7.1f %7.1f %7.2f %7s %9.0f %10.4f %s\n" "$name" "$days" \
          "$which" "$wall_s" "$(awk -v a="$user_s" -v b="$sys_s" 'BEGIN { print a + b }')" "$(timing "$json" case_build)" \
          "$(timing "$json" setup)" "$(timing "$json" fe)" "$(timing "$json" abm)" "$(timing "$json" io)" \
          "$solves" "$(( rss_kb / 1024 ))" "$ing" "$load"
        walls[$which]="${walls[$which]} $wall_s"
        ingrowth_days "$out/timeseries.csv" > "$tmp/$name-$days-$which.ingrowth"
        cp "$out/timeseries.csv" "$tmp/$name-$days-$which.timeseries"
      done
      rm -rf "$tmp/$name-$days-"*"-$r"
    done
    median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
    mb=$(echo "${walls[base]}" | median)
    mn=$(echo "${walls[new]}" | median)
    same=differ
    cmp -s "$tmp/$name-$days-base.ingrowth" "$tmp/$name-$days-new.ingrowth" && same=identical
    # Every column of every day (cell counts, tissue fractions, stresses, stimulus bands, fronts).
    series=differs
    cmp -s "$tmp/$name-$days-base.timeseries" "$tmp/$name-$days-new.timeseries" && series=identical
    diff_pts=$(paste "$tmp/$name-$days-base.ingrowth" "$tmp/$name-$days-new.ingrowth" |
      awk '{ d = $4 - $2; if (d < 0) d = -d; if (d > m) m = d } END { printf "%.3f", m + 0 }')
    summary+=("$(printf "%-22s %5s days: base %.1f s, new %.1f s (medians of %d), speed-up %.2fx; ingrowth %s (largest daily difference %s points); whole timeseries %s" \
      "$name" "$days" "$mb" "$mn" "$repeat" "$(awk -v a="$mb" -v b="$mn" 'BEGIN { print a / b }')" "$same" "$diff_pts" "$series")")
  done
done
echo
for line in "${summary[@]}"; do echo "$line"; done
echo "# load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
