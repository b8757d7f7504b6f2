#!/usr/bin/env bash
# The main job on an already built tree: main-job.sh BUILD_DIR OUT_DIR
#
# omninavd in simulation on the apartment, driven only through the `omninav` CLI, as a robot
# integrator would: the simulated robot (CiA 402 drives on an in-process CAN bus, rendered
# omnidirectional and stereo cameras, people walking) is teleoperated along the world's teaching
# route (`omninav drive`), a visual node is stored at each route point (`omninav node add`) and
# scored by the entropy of its matched feature bearings (poor waypoints are named), then it is
# sent to random nodes (`omninav goto N --wait`): Dijkstra over the taught graph, then per edge
# ALIGNMENT -> GENERAL_POSITIONING (odometry; OBSTACLE_AVOIDANCE when something is in the way) ->
# POSE_STABILIZATION (visual homing). One line per target; a summary and the map at the end.
#   OMNINAV_WORLD (default etc/worlds/apartment.json), OMNINAV_NODES (route points to teach,
#   default 8; 0 = all), OMNINAV_TARGETS (default 3), OMNINAV_SEED (default 1),
#   OMNINAV_LIGHTING (day|night|cycle, default cycle: day and night swap every
#   OMNINAV_LIGHTING_CYCLE_S simulated seconds, default 300),
#   OMNINAV_ROAM=1 also runs the in-process `omninav-bench roam` (longer; its own pictures).
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=$1
out=$2
mkdir -p "$out"
world=${OMNINAV_WORLD:-$top/etc/worlds/apartment.json}
nodes=${OMNINAV_NODES:-8}
targets=${OMNINAV_TARGETS:-3}
seed=${OMNINAV_SEED:-1}
cli="$build/bin/omninav"
work=$(mktemp -d /tmp/omninav-main-job-XXXXXX)
sock="$work/omninavd.sock"
db="$out/map.db"
rm -f "$db" "$db-wal" "$db-shm"
# The shipped simulation config, unpaced (the simulated clock runs as fast as the machine allows;
# the cameras stay in lockstep with it, so the run is the same on any machine).
# The light cycles between day and night (OMNINAV_LIGHTING=day|night|cycle, default cycle).
sed -e 's/^speed_up = .*/speed_up = 0.0/' -e "s/^seed = .*/seed = $seed/" \
  -e "s/^lighting = .*/lighting = \"${OMNINAV_LIGHTING:-cycle}\"/" \
  -e "s/^lighting_cycle_s = .*/lighting_cycle_s = ${OMNINAV_LIGHTING_CYCLE_S:-300.0}/" \
  "$top/etc/omninav-sim.toml" >"$work/omninav-sim.toml"
"$build/bin/omninavd" --config "$work/omninav-sim.toml" --world "$world" --db "$db" \
  --socket "$sock" >"$out/omninavd.log" 2>&1 &
daemon=$!
trap 'kill $daemon 2>/dev/null || true; wait $daemon 2>/dev/null || true; rm -rf "$work"' EXIT
for _ in $(seq 100); do
  "$cli" --socket "$sock" status >/dev/null 2>&1 && break
  sleep 0.1  # waiting for the daemon to bind its socket
done
echo "== omninavd (simulation) on $(basename "$world"): log in $out/omninavd.log"
python3 - "$cli" "$sock" "$world" "$nodes" "$targets" "$seed" "$out" <<'PY'
import json, math, random, subprocess, sys, time
cli, sock, world_path, nodes_wanted, targets, seed, out = sys.argv[1:]
nodes_wanted, targets, seed = int(nodes_wanted), int(targets), int(seed)
world = json.load(open(world_path))

def omninav(*args, check=True):
    r = subprocess.run([cli, "--socket", sock, *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        sys.exit(f"omninav {' '.join(args)}: exit {r.returncode}: {r.stdout}{r.stderr}")
    return r

# Every status sample goes into the run record (daemon/bench/run_record.h) that
# `omninav-bench plot-run` draws: the true trajectory and the phases over time.
record = {"world": world_path, "sim_seconds": 0.0, "nodes": [], "edges": [], "trajectory": [],
          "phases": [], "targets": []}
current_target = -1
def status():
    s = json.loads(omninav("status", "--json").stdout)
    t = s.get("truth")
    if t:
        record["trajectory"].append([s["time_s"], t["x_m"], t["y_m"], current_target])
    phase = s["state"] + ("/" + s["substate"] if s["state"] == "NAVIGATING" and s["substate"] else "")
    if not record["phases"] or record["phases"][-1][1] != phase:
        record["phases"].append([s["time_s"], phase])
    record["sim_seconds"] = s["time_s"]
    return s

def run_for(seconds):
    s = status(); end = s["time_s"] + seconds
    while s["time_s"] < end: s = status()
    return s

def teleop(v, w):
    omninav("drive", "--v", f"{v:.3f}", "--w", f"{w:.3f}", "--for", "0.2")
    return run_for(0.2)

def drive_to(x, y):  # the operator's eyes: steer from where the robot is
    for _ in range(3000):
        t = status()["truth"]
        dx, dy = x - t["x_m"], y - t["y_m"]
        d = math.hypot(dx, dy)
        if d < 0.04: break
        err = math.remainder(math.atan2(dy, dx) - t["theta_rad"], 2 * math.pi)
        teleop(0.0 if abs(err) > 0.5 else min(0.3, 0.8 * d), max(-0.8, min(0.8, 2.0 * err)))
    run_for(0.5)

for _ in range(1000):
    s = status()
    if s["pose"]["valid"] and s["reason"] == "": break
wall0 = time.time()
route = world["route"]
count = len(route) if nodes_wanted <= 0 else min(nodes_wanted, len(route))
print(f"== teaching {count} of the route's {len(route)} places (drive + node add)")
taught = {}   # node id -> true pose when taught (the simulator's ground truth)
scored = set()
poor = set()
def report_scores():
    s = status(); sn = s.get("score_node")
    if sn and sn["node"] not in scored:
        scored.add(sn["node"])
        verdict = "good waypoint" if sn["good"] else \
            "POOR WAYPOINT: its features come from too few directions (homing there is unreliable)"
        print(f"   node {sn['node']}: entropy score {s['score']:.2f} -> {verdict}")
        if not sn["good"]: poor.add(sn["node"])
r = json.loads(omninav("map", "start", "--json").stdout)
first = r["result"]["node"]
taught[first] = status()["truth"]
print(f"   node {first} at the start {route[0]}")
for i in range(1, count):
    x, y = route[i]
    drive_to(x, y)
    report_scores()
    r = json.loads(omninav("node", "add", "--name", f"p{i}", "--json").stdout)
    nid = r["result"]["node"]
    taught[nid] = status()["truth"]
    print(f"   node {nid} ('p{i}') at ({x:.2f}, {y:.2f}), t = {status()['time_s']:.0f} s sim")
# the last node's validation view: 0.35 m on, then back
t = status()["truth"]
drive_to(t["x_m"] - 0.35 * math.cos(t["theta_rad"]), t["y_m"] - 0.35 * math.sin(t["theta_rad"]))
report_scores()
drive_to(t["x_m"], t["y_m"])
omninav("map", "stop")
print(f"== taught {len(taught)} nodes in {status()['time_s']:.0f} s simulated, "
      f"{time.time() - wall0:.0f} s wall")

rng = random.Random(seed)
ids = sorted(taught)
results = []
for k in range(targets):
    cur = status()["node"]
    goal = rng.choice([n for n in ids if n != cur])
    t0, w0 = status()["time_s"], time.time()
    current_target = k
    # The CLI waits for the goal; meanwhile the status samples draw the trajectory.
    proc = subprocess.Popen([cli, "--socket", sock, "goto", str(goal), "--wait", "--timeout", "900"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    while proc.poll() is None:
        status()
        time.sleep(0.05)  # ~20 samples a second of wall time: enough to draw, light on the CPU
    stdout, _ = proc.communicate()
    phases = [l.strip() for l in stdout.splitlines() if l.startswith("  ")]
    s = status()
    tp = taught[goal]
    err = 100 * math.hypot(s["truth"]["x_m"] - tp["x_m"], s["truth"]["y_m"] - tp["y_m"])
    head = abs(math.degrees(math.remainder(s["truth"]["theta_rad"] - tp["theta_rad"], 2 * math.pi)))
    ok = proc.returncode == 0
    results.append((goal, ok, err))
    record["targets"].append({"index": k, "node": goal, "reached": ok and err <= 10.0,
                              "error_cm": err, "heading_deg": head, "start_s": t0,
                              "end_s": s["time_s"], "outcome": "reached" if ok else "not reached"})
    seen = " > ".join(dict.fromkeys(p.split("/")[1] for p in phases if p.startswith("NAVIGATING/") and p.split("/")[1]))
    print(f"target {k + 1}/{targets} -> node {goal:<3} {'reached' if ok else 'NOT reached':<11} "
          f"error {err:5.1f} cm  {s['time_s'] - t0:5.1f} s sim {time.time() - w0:5.0f} s wall  [{seen}]")
reached = sum(1 for _, ok, _ in results if ok)
errs = sorted(e for _, ok, e in results if ok)
print(f"== {reached}/{len(results)} targets reached; final error "
      f"{'max %.1f cm' % errs[-1] if errs else 'n/a'}; collisions {status()['truth']['collisions']}; "
      f"{status()['time_s']:.0f} s simulated in {time.time() - wall0:.0f} s wall")
names = {n["id"]: n["name"] for n in json.loads(omninav("nodes", "--json").stdout)["result"]["nodes"]}
for nid, tp in sorted(taught.items()):
    record["nodes"].append({"id": nid, "name": names.get(nid, str(nid)), "x_m": tp["x_m"],
                            "y_m": tp["y_m"], "poor": nid in poor})
record["edges"] = [[e["from"], e["to"]] for e in
                   json.loads(omninav("edges", "--json").stdout)["result"]["edges"]]
json.dump(record, open(f"{out}/run.json", "w"))
json.dump({"nodes": len(taught), "targets": len(results), "reached": reached,
           "errors_cm": [e for _, _, e in results]}, open(f"{out}/main-job.json", "w"), indent=1)
PY
"$build/bin/omninav-bench" plot-run --run "$out/run.json" --world "$world" --out "$out" >/dev/null
"$cli" --socket "$sock" nodes >"$out/nodes.txt"
"$cli" --socket "$sock" map export --png "$out/map.png" >/dev/null
"$cli" --socket "$sock" map export --dot "$out/map.dot" >/dev/null
kill -TERM $daemon && wait $daemon || true
trap 'rm -rf "$work"' EXIT
cat <<TXT
== In $out:
   roam_map.png   the floor plan with the taught nodes (orange: poor waypoint), the edges and
                  every trajectory (teaching grey, one colour per target)
   roam_phases.png the mode / navigation phase over simulated time
   roam_errors.png the final position error per target (red line: 10 cm)
   roam_targets.csv, run.json  the same as numbers (\`omninav-bench plot-run\` redraws them)
   map.png        the taught graph as omninavd exports it (nodes coloured by waypoint score)
   map.dot        the same graph for GraphViz; nodes.txt: \`omninav nodes\`
   map.db         the SQLite map omninavd kept (open it again with --db)
   main-job.json  the figures; omninavd.log: what the daemon said (phases, scores, stores)
TXT
if [ "${OMNINAV_ROAM:-0}" = 1 ]; then
  echo "== The in-process bench on the same world: omninav-bench roam"
  "$build/bin/omninav-bench" roam --world "$world" --targets "$targets" --people 4 --lighting cycle \
    --seed "$seed" --json "$out/roam.json" --out "$out"
fi
