#!/usr/bin/env bash
# Builds fallens with Clang in build-clang/ (warnings are errors there) and runs the unit tests:
# the code must stay standard C++ that a second compiler takes, as on clusters whose toolchain
# is LLVM-based. Installs Debian's clang first if it is missing (as root).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh clang
CC=clang CXX=clang++ cmake -S . -B build-clang -DCMAKE_CXX_FLAGS=-Werror
cmake --build build-clang -j2
cd build-clang
ctest -L unit --output-on-failure
