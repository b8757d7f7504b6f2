#!/usr/bin/env bash
# The main job on an already built tree: main-job.sh BUILD_DIR OUT_DIR
#
# Teach-and-roam in the simulated apartment: the simulated robot (CiA 402 drives on an in-process
# CAN bus, rendered omnidirectional and stereo cameras, four people walking, day/night light)
# is driven along the world's teaching route, stores one visual node per route point (each scored
# with the waypoint entropy; poor places are named), then goes to random nodes through the graph.
# One line per target; a summary and pictures at the end.
#   OMNINAV_TARGETS (default 5), OMNINAV_WORLD (default etc/worlds/apartment.json),
#   OMNINAV_SEED (default 1), OMNINAV_PEOPLE (default 4)
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=$1
out=$2
mkdir -p "$out"
bench="$build/bin/omninav-bench"
world=${OMNINAV_WORLD:-$top/etc/worlds/apartment.json}
targets=${OMNINAV_TARGETS:-5}
seed=${OMNINAV_SEED:-1}
people=${OMNINAV_PEOPLE:-4}

echo "== What the simulated robot sees at its start pose: $out/render"
"$bench" render --world "$world" --pose "$(python3 -c "import json,sys; print(','.join(map(str, json.load(open(sys.argv[1]))['start'])))" "$world" 2>/dev/null || echo 1.0,2.2,0.0)" \
  --out "$out/render" >/dev/null
echo "== Teach and roam: $targets random targets, $people people, day/night switching every 60 s"
echo "   (a target counts as reached when the robot stops in visual homing within 10 cm of the"
echo "    place it was taught; errors are measured against the simulator's ground truth)"
"$bench" roam --world "$world" --targets "$targets" --people "$people" --lighting cycle \
  --seed "$seed" --json "$out/roam.json" --out "$out"
cat <<TXT
== Pictures in $out:
   roam_map.png     the floor plan with the taught nodes (green: good waypoint, orange: poor),
                    the graph's edges, the teaching drive (grey) and every trip (one colour each)
   roam_phases.png  what the robot was doing over time (mapping, alignment, general positioning
                    by odometry, obstacle avoidance, pose stabilization by visual homing)
   roam_errors.png  final position error of every target against the 10 cm line
   roam.json, roam_targets.csv  the figures
   render/          the camera images at the start pose
TXT
