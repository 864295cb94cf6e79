#!/usr/bin/env bash
# README quick start, command 1: set up, build (Release) and run the main program.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/scripts/bootstrap.sh" release
cd "$root"
./build/release/examples/efio_calib config/davis-ijrr17/DAVIS-IJRR17.yaml --imu config/davis-ijrr17/davis_mpu6150.yaml
