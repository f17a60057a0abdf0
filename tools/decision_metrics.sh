#!/usr/bin/env bash
# Instructions and time of one planning decision on three shipped scenes, as Markdown tables.
#
# Usage:
#   tools/decision_metrics.sh BINARY OUTDIR
#
# BINARY is a built clutterpick (e.g. build/clutterpick); OUTDIR receives, per scene and
# method, the callgrind profile (*.callgrind.out), the plan's JSON (*.plan.json) and the
# native plan times (*.times), and summary.md, which is also printed.
#
# For each scene, `BINARY plan SCENE --json --seed 0` (the default 1000 simulations) runs
#   - once under `valgrind --tool=callgrind`: the instructions (Ir) of the whole run and the
#     inclusive Ir of each function in DECISION_SYMBOLS, read from the profile with
#     callgrind_annotate. Instructions repeat exactly from run to run, whatever the load;
#   - RUNS times natively: the median and least of the plan's own plan_ms (wall clock, so only
#     indicative on a loaded machine).
# A decision is one call of the planner: DECISION_SYMBOLS' first entry by default,
# `clutterpick::planner::PomcpPlanner::Decide(` (the problem set up and the POMCP search, what
# plan_ms times); the second, `Pomcp<State, ClutterWorkspace>::Search`, is the tree search alone.
# Where a revision names its decision otherwise, give its symbols (callgrind's demangled names; a
# prefix is enough: builds before 2026-12-24 named them 'clutterpick::agent::Agent::Search()' and
# 'clutterpick::pomdp::Pomcp<clutterpick::core::State>::Search('); a symbol the run never
# enters is reported as "–". BASELINE=1 adds a second callgrind run at --sims 1 per scene and reports
# the run's Ir minus that one's, the decision's cost without naming any symbol.
#
# Environment (defaults in brackets):
#   SCENES            scene files [scenes/pattern05.json scenes/sceneB_003.json
#                     scenes/slide_board_001.json, under the binary's source tree or SCENE_DIR]
#   SCENE_DIR         where the scenes are [the checkout BINARY was built from, else .]
#   METHODS           methods to plan with [proposed]
#   RUNS              native runs per scene for plan_ms [5]
#   BASELINE          1: also the --sims 1 difference [0]
#   DECISION_SYMBOLS  functions whose inclusive Ir is reported, separated by '|'
#                     [clutterpick::planner::PomcpPlanner::Decide(|
#                      clutterpick::pomdp::Pomcp<clutterpick::core::State,
#                      clutterpick::planner::ClutterWorkspace>::Search(]
#
# Valgrind 3.19 cannot run the RDTSCP instruction where the CPU does not announce it, and
# libhwy (loaded through OpenCV's image codecs) runs it while loading; there a one-function
# stand-in for hwy::platform::TimerResolution, compiled into OUTDIR, is preloaded under
# valgrind only. Nothing of the planner calls it.
#
# Takes about a minute per scene under callgrind on an idle core (twice with BASELINE=1).
#
# Example, before and after a change:
#   tools/decision_metrics.sh /path/to/old/build/clutterpick before-decisions/
#   tools/decision_metrics.sh build/clutterpick after-decisions/
set -euo pipefail

if [[ $# -ne 2 ]]; then
  sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
  exit 2
fi
binary=$(realpath "$1")
outdir=$2
[[ -x $binary ]] || { echo "decision_metrics.sh: $1: not an executable" >&2; exit 2; }
for tool in valgrind callgrind_annotate; do
  command -v "$tool" > /dev/null || { echo "decision_metrics.sh: $tool not found" >&2; exit 2; }
done
mkdir -p "$outdir"
outdir=$(realpath "$outdir")

# The checkout the binary comes from: its CMake cache names the source directory.
if [[ -z ${SCENE_DIR:-} ]]; then
  cache=$(dirname "$binary")/CMakeCache.txt
  SCENE_DIR=.
  if [[ -f $cache ]]; then
    SCENE_DIR=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$cache")
  fi
fi
scenes=${SCENES:-scenes/pattern05.json scenes/sceneB_003.json scenes/slide_board_001.json}
methods=${METHODS:-proposed}
runs=${RUNS:-5}
baseline=${BASELINE:-0}
default_symbols='clutterpick::planner::PomcpPlanner::Decide('
default_symbols+='|clutterpick::pomdp::Pomcp<clutterpick::core::State, clutterpick::planner::ClutterWorkspace>::Search('
symbols=${DECISION_SYMBOLS:-$default_symbols}
IFS='|' read -r -a symbol_list <<< "$symbols"

# The RDTSCP stand-in, where the CPU hides the instruction from valgrind and libhwy is loaded.
preload=
if ! grep -qw rdtscp /proc/cpuinfo && [[ $(ldd "$binary") == *libhwy* ]]; then
  cat > "$outdir/hwy_timer_stub.cc" << 'EOF'
// Stands in for libhwy's timer calibration, whose RDTSCP valgrind cannot run on this CPU.
#include <cstdint>
namespace hwy::platform {
uint64_t TimerResolution() { return 1; }
}  // namespace hwy::platform
EOF
  c++ -O2 -shared -fPIC -o "$outdir/hwy_timer_stub.so" "$outdir/hwy_timer_stub.cc"
  preload=$outdir/hwy_timer_stub.so
fi

# Ir of a whole run, from a callgrind profile.
total_ir() { sed -n 's/^summary: *//p; s/^totals: *//p' "$1" | head -1 | awk '{print $1}'; }

# Inclusive Ir of the function whose demangled name starts with $2, from profile $1.
symbol_ir() {
  callgrind_annotate --inclusive=yes --threshold=100 "$1" 2> /dev/null |
    grep -F ":$2" | head -1 | awk '{gsub(",", "", $1); print $1}'
}

# Median and least of numbers, one a line.
median_min() { sort -g | awk '{v[NR]=$1} END {if (NR == 0) {print "– –"; exit}
  m = (NR % 2) ? v[(NR+1)/2] : (v[NR/2] + v[NR/2+1]) / 2; printf "%.1f %.1f\n", m, v[1]}'; }

millions() { [[ -n $1 ]] && awk -v x="$1" 'BEGIN {printf "%.1f M", x / 1e6}' || echo "–"; }

callgrind() {  # callgrind OUT ARGS...: one plan under callgrind, profile to OUT
  local out=$1
  shift
  if ! LD_PRELOAD=$preload valgrind --tool=callgrind --callgrind-out-file="$out" \
    "$binary" plan "$@" > "$out.json" 2> "$out.log"; then
    echo "decision_metrics.sh: plan $* failed under valgrind; its log: $out.log" >&2
    exit 1
  fi
}

header="| scene | method | action | model calls | Ir of the run"
rule="|---|---|---|---:|---:"
for s in "${symbol_list[@]}"; do
  header+=" | Ir of \`${s}\`"
  rule+="|---:"
done
[[ $baseline == 1 ]] && { header+=" | Ir run − run at --sims 1"; rule+="|---:"; }
header+=" | plan_ms median | plan_ms least |"
rule+="|---:|---:|"
rows=()

for scene in $scenes; do
  path=$SCENE_DIR/$scene  # the binary's own checkout's scene first
  [[ -f $path ]] || path=$scene
  [[ -f $path ]] || { echo "decision_metrics.sh: $scene: no such scene" >&2; exit 2; }
  name=$(basename "$path" .json)
  for method in $methods; do
    stem=$outdir/$name.$method
    echo "decision_metrics.sh: $name $method under callgrind" >&2
    callgrind "$stem.callgrind.out" "$path" --method "$method" --seed 0 --json
    cp "$stem.callgrind.out.json" "$stem.plan.json"
    action=$(sed -n 's/^  "action": "\(.*\)",$/\1/p' "$stem.plan.json")
    calls=$(sed -n 's/^  "model_calls": \([0-9]*\),$/\1/p' "$stem.plan.json")
    row="| $name | $method | ${action:-none} | ${calls:-–}"
    row+=" | $(millions "$(total_ir "$stem.callgrind.out")")"
    for s in "${symbol_list[@]}"; do
      row+=" | $(millions "$(symbol_ir "$stem.callgrind.out" "$s")")"
    done
    if [[ $baseline == 1 ]]; then
      echo "decision_metrics.sh: $name $method at --sims 1 under callgrind" >&2
      callgrind "$stem.sims1.callgrind.out" "$path" --method "$method" --seed 0 --json --sims 1
      full=$(total_ir "$stem.callgrind.out")
      base=$(total_ir "$stem.sims1.callgrind.out")
      row+=" | $(millions $((full - base)))"
    fi
    echo "decision_metrics.sh: $name $method, $runs native runs" >&2
    : > "$stem.times"
    for ((r = 0; r < runs; ++r)); do
      "$binary" plan "$path" --method "$method" --seed 0 --json |
        sed -n 's/^  "plan_ms": \([0-9.]*\),$/\1/p' >> "$stem.times"
    done
    read -r med least < <(median_min < "$stem.times")
    row+=" | $med | $least |"
    rows+=("$row")
  done
done

{
  echo "# Decisions of \`$binary\`"
  echo
  echo "\`plan SCENE --method M --seed 0 --json\`, default simulations; Ir under"
  echo "\`valgrind --tool=callgrind\` (inclusive Ir of each named function, by callgrind_annotate);"
  echo "plan_ms over $runs native runs, wall clock."
  echo "$(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores,"
  echo "load $(cut -d' ' -f1-3 /proc/loadavg)."
  echo
  echo "$header"
  echo "$rule"
  printf '%s\n' "${rows[@]}"
} | tee "$outdir/summary.md"
