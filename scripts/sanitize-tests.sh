#!/usr/bin/env bash
# Builds fallens with AddressSanitizer and UndefinedBehaviorSanitizer in build-sanitize/ and runs
# every test but the Slurm one there. Unit tests also check for leaks; the others run under
# mpirun or start the tools, whose libraries (Open MPI) keep memory to the end, so leak checks
# are off for them. Any sanitizer report fails the test that caused it.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-sanitize -DFALLENS_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build-sanitize -j2
cd build-sanitize
ASAN_OPTIONS=detect_leaks=1 ctest -L unit --output-on-failure
ASAN_OPTIONS=detect_leaks=0 ctest -LE 'unit|slurm' --output-on-failure
