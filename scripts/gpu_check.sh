#!/usr/bin/env bash
# The device backend on a GPU machine, in one short run: configure with CUDA for this machine's
# GPU, build the GPU tests, the benchmark and the app, run them, and leave every result and log
# in OUTDIR (so the figures can be taken wherever a GPU is lent).
#
#   scripts/gpu_check.sh OUTDIR [BUILD_DIR]
#
# OUTDIR gets: nvidia-smi.txt, configure.log, build.log, gpu_tests.log (the backend's whole
# suite against the CPU solver), cuda.csv + bench.log (bench_cuda, with the CPU solver beside),
# app.log + app_summary.json (vbd run --backend cuda), status.txt (what passed).
set -u
out=${1:?usage: scripts/gpu_check.sh OUTDIR [BUILD_DIR]}
build=${2:-build-gpu}
mkdir -p "$out"
status="$out/status.txt"
: > "$status"
step() {  # step NAME LOG COMMAND...: runs it, logs it, records pass/fail
  local name=$1 log=$2
  shift 2
  local t0=$SECONDS
  if "$@" > "$out/$log" 2>&1; then
    echo "$name: ok ($((SECONDS - t0)) s)" >> "$status"
  else
    echo "$name: FAILED rc=$? ($((SECONDS - t0)) s), see $log" >> "$status"
    return 1
  fi
}
nvidia-smi > "$out/nvidia-smi.txt" 2>&1 || echo "nvidia-smi: none" >> "$status"
jobs=$(nproc 2>/dev/null || echo 4)
step configure configure.log cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DVBD_WITH_CUDA=ON \
  -DCMAKE_CUDA_ARCHITECTURES=native -DVBD_BUILD_TESTS=ON -DVBD_BUILD_BENCHMARKS=ON \
  -DVBD_BUILD_APPS=ON -DVBD_BUILD_FUZZERS=OFF -DVBD_WITH_DEVICE_OMP=OFF || { cat "$status"; exit 1; }
step build build.log cmake --build "$build" -j "$jobs" --target vbd_cuda_gpu_tests bench_cuda vbd_app \
  || { cat "$status"; exit 1; }
step gpu_tests gpu_tests.log "$build/tests/cuda/vbd_cuda_gpu_tests"
step bench bench.log "$build/bench/bench_cuda" --reals float,double --cpu --steps 5 --warmup 2 \
  --csv "$out/cuda.csv"
step app app.log "$build/apps/vbd" run beam --backend cuda --frames 30 --quiet \
  --summary-json "$out/app_summary.json"
cat "$status"
! grep -q FAILED "$status"
