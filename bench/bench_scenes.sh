#!/usr/bin/env bash
# Every built-in scene and every scenes/*.json as `vbd run` runs it (its own damping, contacts
# and settings), at 1 and 2 threads: ms per step, µs per vertex update (ms per step / (sweeps
# per step × vertices)), sweeps, contacts, the largest relative residual, stalled steps and
# the peak resident memory per vertex (whole process, so small scenes carry the program's own
# ~10 MB), and the heap the scene holds at the end of the run per vertex and per element (the
# summary's heap_bytes: the scene, its solver and the run's buffers). Writes a CSV (default bench/results/scenes.csv) with the command and load in its
# header, and echoes it.
#
#   bash bench/bench_scenes.sh [VBD_EXE] [--frames N] [--threads 1,2] [--csv PATH]
#
# Defaults: build/apps/vbd, 30 frames, threads 1,2. Timings are the app's own per-step means
# over the whole run (first steps included).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
vbd=build/apps/vbd
frames=30
threads=1,2
csv=bench/results/scenes.csv
if [[ $# -gt 0 && $1 != --* ]]; then vbd=$1; shift; fi
while [[ $# -gt 0 ]]; do
  case $1 in
    --frames) frames=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --csv) csv=$2; shift 2 ;;
    -h|--help) sed -n 2,13p "$0"; exit 0 ;;
    *) echo "bench_scenes.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[[ -x $vbd ]] || { echo "bench_scenes.sh: $vbd is not an executable (build it first)" >&2; exit 1; }
[[ -x /usr/bin/time ]] || { echo "bench_scenes.sh: needs /usr/bin/time (Debian: apt-get install time)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# awk reads the whole help (no early exit): an early exit would close the pipe on the program,
# whose SIGPIPE fails the pipeline under pipefail, now and then, with no message.
builtin=$("$vbd" run --help | awk '/^Scenes/{s=1; next} s == 1 && /^  [a-z_]+ /{print $1} s == 1 && /^$/{s=2}')
{
  echo "# bench_scenes.sh: vbd run of every scene, $frames frames, $(date -u '+%Y-%m-%d %H:%M UTC'), load $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
  echo "# command: bash bench/bench_scenes.sh $vbd --frames $frames --threads $threads --csv $csv"
  echo "scene,threads,vertices,elements,ms_per_step,us_per_vertex_update,sweeps_per_step,contacts_max,relative_residual_max,stalled_steps,peak_rss_bytes_per_vertex,heap_bytes_per_vertex,heap_bytes_per_element"
} >"$tmp/out.csv"
# A top-level field of the summary JSON (python3's json module: any layout); strings unquoted,
# other values as JSON writes them (null, true, 0.25).
field() { python3 -c 'import json, sys; v = json.load(open(sys.argv[2])).get(sys.argv[1], ""); print(v if isinstance(v, str) else json.dumps(v))' "$1" "$2"; }
for scene in $builtin scenes/*.json; do
  for t in ${threads//,/ }; do
    name=$(basename "$scene" .json)
    /usr/bin/time -f '%M' -o "$tmp/rss" "$vbd" run "$scene" --frames "$frames" --threads "$t" --quiet \
      --summary-json "$tmp/s.json" >"$tmp/log" 2>&1 || { echo "bench_scenes.sh: $scene failed: $(tail -2 "$tmp/log")" >&2; continue; }
    s=$tmp/s.json
    nv=$(field vertices "$s"); ne=$(field elements "$s")
    ms=$(field ms_per_step_mean "$s"); sw=$(field sweeps_per_step_mean "$s")
    us=$(awk -v ms="$ms" -v sw="$sw" -v nv="$nv" 'BEGIN{printf "%.3f", (sw > 0 && nv > 0) ? 1000 * ms / (sw * nv) : 0}')
    rss=$(awk -v kb="$(tail -1 "$tmp/rss")" -v nv="$nv" 'BEGIN{printf "%.0f", 1024 * kb / nv}')
    heap=$(field heap_bytes "$s")
    hv=$(awk -v b="$heap" -v n="$nv" 'BEGIN{if (b == "null" || b == "") print ""; else printf "%.0f", b / n}')
    he=$(awk -v b="$heap" -v n="$ne" 'BEGIN{if (b == "null" || b == "" || n == 0) print ""; else printf "%.0f", b / n}')
    echo "$name,$t,$nv,$ne,$ms,$us,$sw,$(field contacts_max "$s"),$(field relative_residual_max "$s"),$(field stalled_steps "$s"),$rss,$hv,$he" >>"$tmp/out.csv"
  done
done
mkdir -p "$(dirname "$csv")"
cp "$tmp/out.csv" "$csv"
cat "$csv"
