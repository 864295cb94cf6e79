#!/usr/bin/env bash
# README quick start, command 2: set up and build if needed, then run the whole test suite.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/scripts/bootstrap.sh" release
cd "$root"
ctest --preset release -j "$(nproc)"
