#!/usr/bin/env bash
# README quick start, command 1: set up, build (Release) and run the main job on the
# built-in simulated sequence. Until efio_run lands this is: simulate a sequence, inspect
# it, and render a motion-compensated event frame from it.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/scripts/bootstrap.sh" release
cd "$root"
bin=build/release/examples
out=build/demo
"$bin/efio_sim" --scene poster --motion 6dof --duration 5 --static 1.5 --seed 1 --out "$out/sequence"
"$bin/efio_inspect" "$out/sequence"
"$bin/efio_calib" "$out/sequence/camchain-imucam.yaml"
t_to=4.5
"$bin/efio_render" --events "$out/sequence/events.txt" --calib "$out/sequence/calib.txt" \
  --from 4.48 --to "$t_to" --out "$out/events_plain.png"
"$bin/efio_render" --events "$out/sequence/events.txt" --calib "$out/sequence/calib.txt" \
  --from 4.48 --to "$t_to" --groundtruth "$out/sequence/groundtruth.txt" --depth 1.5 --out "$out/events_compensated.png"
echo "demo: outputs in $out/ (sequence/, events_plain.png, events_compensated.png)"
