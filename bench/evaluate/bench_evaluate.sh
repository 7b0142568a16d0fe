#!/usr/bin/env bash
# Time and memory of full and reduced-horizon evaluations of one design, in one run on one machine:
# wall time split into closure + lattice, day-0 stress, FE updates, cell steps and I/O (from
# evaluation.json's timing_s), peak RSS (from /usr/bin/time), and the reduced/full cost ratio.
#   bench/evaluate/bench_evaluate.sh [design] [stimulus] [days ...]
#   bench/evaluate/bench_evaluate.sh designs/axial_type2.toml elastic 60 150
# Needs a Release build in build/ (scripts/build.sh) and /usr/bin/time (scripts/install_deps.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
design=${1:-designs/axial_type2.toml}
stimulus=${2:-elastic}
shift $(( $# > 2 ? 2 : $# ))
horizons=("$@")
[ ${#horizons[@]} -eq 0 ] && horizons=(60 150)
exe=build/src/cli/fgscaffold
[ -x "$exe" ] || { echo "bench_evaluate: $exe not found: run scripts/build.sh first" >&2; exit 2; }
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
threads=${FGS_BENCH_THREADS:-2}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Value of "key": number in the timing_s block of an evaluation.json.
timing() { sed -n '/"timing_s"/,/}/p' "$1" | grep "\"$2\"" | sed 's/.*: *\([0-9.eE+-]*\).*/\1/'; }

echo "# evaluate bench: $design, stimulus $stimulus, $threads threads, $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
printf "%6s %9s %9s %9s %9s %9s %9s %10s %9s\n" days wall_s case_s day0_s fe_s abm_s io_s peak_MiB fe_solves
declare -A wall
for days in "${horizons[@]}"; do
  out="$tmp/eval$days"
  /usr/bin/time -f "%M %e" -o "$tmp/time$days" "$exe" evaluate "$design" --days "$days" --stimulus "$stimulus" \
    --threads "$threads" --quiet --checkpoint-every 10 --out "$out" >/dev/null
  read -r rss_kb wall_s < "$tmp/time$days"
  wall[$days]=$wall_s
  json="$out/evaluation.json"
  solves=$(grep '"fe_solves"' "$json" | sed 's/.*: *\([0-9]*\).*/\1/')
  printf "%6s %9s %9.1f %9.1f %9.1f %9.1f %9.2f %10.0f %9s\n" "$days" "$wall_s" "$(timing "$json" case_build)" \
    "$(timing "$json" setup)" "$(timing "$json" fe)" "$(timing "$json" abm)" "$(timing "$json" io)" \
    "$(( rss_kb / 1024 ))" "$solves"
done
if [ ${#horizons[@]} -ge 2 ]; then
  first=${horizons[0]}; last=${horizons[${#horizons[@]}-1]}
  awk -v a="${wall[$first]}" -v b="${wall[$last]}" -v d1="$first" -v d2="$last" \
    'BEGIN { printf "cost of a %d-day evaluation / a %d-day one: %.2f\n", d1, d2, a / b }'
fi
