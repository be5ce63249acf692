#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang (-fsanitize=fuzzer,address,undefined) in
# build-fuzz/ and runs each for N seconds (default 30):
#
#   bash fuzz/run_fuzzers.sh [seconds] [target...]      targets: fuzz_msh fuzz_tetgen fuzz_vtk
#                                                        fuzz_obj fuzz_obj_file fuzz_frame fuzz_vtu
#                                                        fuzz_scene fuzz_scene_step
#
# Seeds come from fuzz/corpus/<target>/ (read only); what the fuzzer learns goes to
# build-fuzz/corpus/<target>/. Exits non-zero when any fuzzer finds a crash, a sanitizer
# report, a leak or a timeout; the input that did it is in build-fuzz/artifacts/ (replay it with
# `build-fuzz/fuzz/<target> <file>`). VBD_FUZZ_JOBS sets the build parallelism (default nproc).
# Inputs may grow to VBD_FUZZ_MAX_LEN bytes (default 256 KiB: large enough that costs growing
# with the input's size, such as a quadratic check, show up as slow units or timeouts).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

seconds="${1:-30}"
if [[ $# -gt 0 ]]; then shift; fi
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  targets=(fuzz_msh fuzz_tetgen fuzz_vtk fuzz_obj fuzz_obj_file fuzz_frame fuzz_vtu fuzz_scene fuzz_scene_step)
fi
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [[ "$seconds" -lt 1 ]]; then
  echo "run_fuzzers.sh: seconds must be a positive integer, got '$seconds'" >&2
  exit 2
fi

for tool in clang clang++; do
  if ! command -v "$tool" >/dev/null; then
    echo "run_fuzzers.sh: $tool not found (Debian: apt-get install clang)" >&2
    exit 1
  fi
done

build=build-fuzz
echo "== fuzzers (clang, ASan + UBSan, $build/): ${targets[*]}, ${seconds} s each"
san="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
# The library gets coverage instrumentation (fuzzer-no-link); the targets add -fsanitize=fuzzer.
CC=clang CXX=clang++ cmake -S . -B "$build" \
  -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_FLAGS="-O1 -g -D_GLIBCXX_ASSERTIONS -fsanitize=fuzzer-no-link ${san}" \
  -DCMAKE_EXE_LINKER_FLAGS="${san}" \
  -DVBD_BUILD_FUZZERS=ON -DVBD_BUILD_TESTS=OFF -DVBD_BUILD_APPS=OFF -DVBD_BUILD_BENCHMARKS=OFF \
  -DVBD_WITH_OPENMP=OFF -DVBD_WITH_ASSIMP=OFF -DVBD_WITH_FCL=OFF -DVBD_WITH_CUDA=OFF \
  -DVBD_INSTALL=OFF >/dev/null
cmake --build "$build" -j"${VBD_FUZZ_JOBS:-$(nproc)}" --target "${targets[@]}"

mkdir -p "$build/artifacts"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
failed=()
summary=()
for t in "${targets[@]}"; do
  mkdir -p "$build/corpus/$t"
  dict=()
  # Targets that share a format share its dictionary and seeds.
  base=$t
  case $t in fuzz_obj_file) base=fuzz_obj ;; fuzz_scene_step) base=fuzz_scene ;; esac
  if [[ -f "fuzz/dict/$base.dict" ]]; then dict=("-dict=fuzz/dict/$base.dict"); fi
  log="$build/$t.log"
  echo "== $t: ${seconds}s"
  status=0
  "$build/fuzz/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len="${VBD_FUZZ_MAX_LEN:-262144}" \
    -print_final_stats=1 -artifact_prefix="$build/artifacts/$t-" "${dict[@]}" \
    "$build/corpus/$t" "fuzz/corpus/$base" >"$log" 2>&1 || status=$?
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 || true)
  if [[ $status -ne 0 ]]; then
    failed+=("$t")
    tail -n 60 "$log"
    summary+=("$t: FAILED (exit $status) after ${runs:-?} runs; log $log")
  else
    summary+=("$t: ok, ${runs:-?} runs, ${cov:-cov: ?}")
  fi
done

echo "== fuzz summary"
printf '  %s\n' "${summary[@]}"
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "fuzzers found problems: ${failed[*]} (inputs in $build/artifacts/)" >&2
  exit 1
fi
