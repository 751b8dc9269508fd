#!/usr/bin/env bash
# make demo: the whole mission in simulation on the default world, headless (roslaunch
# orchard_bringup mission.launch); prints where the report is.
set -euo pipefail
OUTPUT="${1:-$ORCHARD_ROOT/results/demo}"
mkdir -p "$OUTPUT"
started=$(date +%s)
roslaunch orchard_bringup mission.launch output:="$OUTPUT" 2>&1 | tee "$OUTPUT/demo.log" \
  | grep --line-buffered -E "\[mission\]|orchard_sim\] (world|t=|collision)|ERROR|FATAL" \
  | grep --line-buffered -v "REQUIRED process" || true
echo "[demo] wall time $(( $(date +%s) - started )) s"
if [ ! -f "$OUTPUT/mission.json" ]; then
  echo "[demo] the mission wrote no mission.json; log: $OUTPUT/demo.log" >&2; exit 1
fi
python3 - "$OUTPUT" <<'PY' || { echo "[demo] the mission did not finish: see $OUTPUT/mission.json and $OUTPUT/demo.log" >&2; exit 1; }
import json, sys
m = json.load(open(sys.argv[1] + "/mission.json"))["mission"]
print("[demo] mission: %s; %s waypoints visited, %s skipped, %s collisions; sim %.0f s in wall %.0f s "
      "(real-time factor %s)" % ("finished" if m["finished"] else "stopped in %s: %s" % (m["stopped_in"], m["reason"]),
      m["visited_waypoints"], m["skipped_waypoints"], m["collisions"], m["sim_time_s"] or 0, m["wall_time_s"] or 0,
      "%.2f" % m["real_time_factor"] if m["real_time_factor"] else "n/a"))
sys.exit(0 if m["finished"] else 1)
PY
echo "[demo] mission: $OUTPUT/mission.json, bag $OUTPUT/mission.bag, top view $OUTPUT/mission_top_view.png"
if [ -f "$OUTPUT/report.md" ]; then
  # The report is for people: check that report.html opens in a real (headless) browser with every plot.
  python3 - "$OUTPUT/report.html" <<'PY' || { echo "[demo] $OUTPUT/report.html does not render every image" >&2; exit 1; }
import sys
from orchard_bringup.report.browser_check import broken_images, check_html
result = check_html(sys.argv[1])
bad = broken_images(result)
print("[demo] report.html opened in %s: %d images, %d broken" % (result["browser"], len(result["images"]), len(bad)))
sys.exit(1 if bad else 0)
PY
  echo "[demo] report: $OUTPUT/report.md ($OUTPUT/report.json, $OUTPUT/report.html)"
else
  echo "[demo] no report.md was written (see mission.json 'mission.report'); log: $OUTPUT/demo.log" >&2; exit 1
fi
