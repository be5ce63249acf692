#!/usr/bin/env bash
# Configures vbd (Release) into build/, builds it and runs every test with ctest.
# Extra arguments are passed to the configure step, e.g. `bash scripts/test.sh -DVBD_WITH_FCL=ON`.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# nvcc, when NVIDIA's toolkit is installed: the CUDA backend (vbd::cuda, sm_80/90, warnings as
# errors) is then built too, with its GPU tests (skipped, exit 77, without a GPU) and the
# cuda_device_headers test. The same device code runs on Thrust's OpenMP system either way
# (vbd::cuda_omp, ctest label `device`). -DVBD_WITH_CUDA=OFF as an argument turns CUDA off.
cuda=()
if [[ -x /usr/local/cuda/bin/nvcc ]]; then
  [[ ":$PATH:" != *":/usr/local/cuda/bin:"* ]] && export PATH="/usr/local/cuda/bin:$PATH"
  cuda=(-DVBD_WITH_CUDA=ON)
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DVBD_BUILD_TESTS=ON "${cuda[@]}" "$@"
cmake --build build -j"$(nproc)"
# As many tests at a time as there are cores: most of them are short and single-threaded.
ctest --test-dir build --output-on-failure -j"$(nproc)"
