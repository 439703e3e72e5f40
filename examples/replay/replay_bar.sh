#!/bin/sh
# A synthetic recording of the built-in bar replayed through `proprio estimate` (docs/replay.md):
# simulate writes the sensor log, the markers and the force sensor's log of a quasi-static load on
# the bar's first segment; estimate runs the log through that case's estimator and compares.
# Run from the repository's root after a build: examples/replay/replay_bar.sh [OUT]  (about 1 min)
set -e
proprio=${PROPRIO:-build/proprio}
out=${1:-replay-out}
robot=examples/robots/bar.yaml
"$proprio" simulate "$robot" --duration 4 --seed 2 --force-cutoff 0.3 --snapshots 0 --out "$out/truth" \
  --sensor-log "$out/sensors.csv" --force-log "$out/force.csv" --markers "$out/markers.trc"
"$proprio" estimate "$robot" --log "$out/sensors.csv" --case seg0 --markers "$out/markers.trc" \
  --marker-sites "$out/markers.trc.sites" --force-log "$out/force.csv" --out "$out/estimate"
# The same log as a robot would stream it: one line of estimates per line read.
"$proprio" estimate "$robot" --log - --case seg0 < "$out/sensors.csv" | tail -n 2
