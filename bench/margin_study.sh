#!/usr/bin/env bash
# The margins of docs/margin.md "Margins of Kang, Lee and PX4": command latency and mass error against
# `recovered`, and a steady wind (with drag) against `tracking_error_bounded`, each at 1 % with 95 %
# confidence, for the comparison configs (configs/compare) on starts with tilt <= 60 deg. One margin report
# per controller and quantity in OUT (default out/margin_study).
#
#   bench/margin_study.sh [OUT]        QUADSIM (default build/quadsim)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-out/margin_study}"
q="${QUADSIM:-$here/build/quadsim}"
c="$here/configs/compare"
mkdir -p "$out"
drag='vehicle.aerodynamics={"parasitic_drag":[0.015,0.015,0.025],"rotor_drag_xy":2.5e-4,"rotor_drag_z":1.25e-4}'
tilt='montecarlo.attitude={"distribution":"tilt_limited","max_tilt_deg":60}'
for k in kang_dt lee px4; do
  "$q" margin "$c/$k.json" --set "$tilt" --vary actuation.latency=0:0.06 --claim recovered --abs-tol 0.002 -q \
    -o "$out/latency_$k.json" || true
  "$q" margin "$c/$k.json" --set "$tilt" --vary model_error.mass=1:2 --claim recovered --rel-tol 0.02 -q \
    -o "$out/mass_$k.json" || true
  "$q" margin "$c/$k.json" --set "$tilt" --set "$drag" --set 'environment.wind={"steady":[0,0,0]}' \
    --vary 'environment.wind.steady[0]=0:15' --claim tracking_error_bounded --abs-tol 0.5 -q -o "$out/wind_$k.json" || true
done
for f in "$out"/*.json; do "$q" show "$f" --json | /usr/bin/python3 -c '
import json, sys
r = json.load(sys.stdin)
print(f"{sys.argv[1]}: {r[\"status\"]} {r[\"critical\"]} in {r[\"flights\"]} flights")' "$(basename "$f")"; done
