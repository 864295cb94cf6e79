#!/usr/bin/env bash
# README quick start, command 1: set up, build (Release) and run the main job, efio_run,
# on the built-in simulated sequence: all three modes, the accuracy table, and the
# trajectories, metrics and plots in build/demo/<mode>/.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/scripts/bootstrap.sh" release
cd "$root"
build/release/examples/efio_run --out build/demo
