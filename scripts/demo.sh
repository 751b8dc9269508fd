#!/usr/bin/env bash
# make demo: the simulated flight, headless; prints where the report is.
set -euo pipefail
OUTPUT="${1:-$ORCHARD_ROOT/results/demo}"
mkdir -p "$OUTPUT"
roslaunch orchard_bringup demo.launch output:="$OUTPUT" 2>&1 | tee "$OUTPUT/demo.log" \
  | grep --line-buffered -E "demo_flight\]|orchard_sim\]|ERROR|FATAL" | grep --line-buffered -v "REQUIRED process" || true
if [ -f "$OUTPUT/report.json" ]; then
  python3 -c "import json,sys; m=json.load(open(sys.argv[1]))['mission']; sys.exit(0 if m['finished'] else 1)" "$OUTPUT/report.json" \
    || { echo "[demo] the flight did not finish: see $OUTPUT/report.md"; exit 1; }
  echo "[demo] report: $OUTPUT/report.md ($OUTPUT/report.json, $OUTPUT/top_view.png)"
else
  echo "[demo] no report was written; log: $OUTPUT/demo.log" >&2; exit 1
fi
