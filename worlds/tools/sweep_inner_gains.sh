#!/usr/bin/env bash
# Grid over the adaptive inner loops' free gains for one scenario: the
# (3.23) gain scale for MRAC, and the scale with gamma_Lambda for CMRAC.
# Prints one line per point: law, gains, crashed, total error norm, altitude
# drop, departure radius, health estimate. The gains in worlds/ch*.yaml were
# chosen from this grid: the lowest total error norm without a crash or a
# controller fault, and with a health estimate in (0.5, 1.2].
# usage: worlds/tools/sweep_inner_gains.sh worlds/ch5_altitude_regulation.yaml
set -euo pipefail
world=$1
raven=${RAVEN:-./build/raven}
tmp=$(mktemp -d)
for gs in 0.003 0.01 0.03 0.1; do
  for law in mrac cmrac; do
    for gl in 0 0.01 0.1; do
      [ "$law" = mrac ] && [ "$gl" != 0 ] && continue
      $raven compare "$world" -q --inner $law --out "$tmp/run" \
        --set "vehicles.0.controller.tuning={$law: {gain_scale: $gs, gamma_Lambda: $gl}}" > /dev/null
      python3 - "$tmp/run/$law/summary.json" "$law" "$gs" "$gl" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); v = s["vehicles"][0]; f = v["flight"]
fault = any(e["kind"] == "controller_fault" for e in s["events"])
def g(k):
    x = f.get(k); return "-" if x is None else "%.4g" % x
print("%-6s gain_scale=%-6s gamma_Lambda=%-5s crashed=%d fault=%d error_total=%s altitude_drop=%s departure=%s lambda_hat=%s" % (
    sys.argv[2], sys.argv[3], sys.argv[4], v["crashed"], fault, g("error_norm_total"), g("altitude_drop_m"),
    g("departure_radius_m"), g("lambda_hat_final")))
PY
    done
  done
done
rm -rf "$tmp"
