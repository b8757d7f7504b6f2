// Node storage: what the storage thread does with the map file (storage/MapStore) for the state
// machine — store a node for Effect::kStoreNode (with the edge from the node it connects to, in
// one transaction), record a node's waypoint score (Eq. 3) from its validation view, and load the
// taught graph back (start-up, restart after kill -9).
//
// Thread-safety: the thread that owns the MapStore (omninavd's storage thread; the roam bench's
// single thread).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "daemon/services/node_view.h"
#include "daemon/services/observation.h"
#include "drivers/base/status.h"
#include "nav/homing/waypoint_score.h"
#include "nav/statemachine/effects.h"
#include "storage/map_store.h"

namespace omninav::services {

struct NodeCapture {
  FeatureSet features;
  std::string lighting;       // the simulator's light name, or "" when unknown
  double mean_intensity = 0;  // mean grey level of the panorama
};

// The fewest features a stored node may have: Eq. 3's 40-match floor (WaypointScoreOptions).
inline constexpr size_t kMinNodeFeatures = 40;

// Loop closure by proximity. Teaching connects each node to the one before it, so a route that
// comes back past a place it left (the apartment's corridor: out through a bedroom and back in
// 0.31 m from where it left) has no edge between the two neighbours, and every trip between
// them went round the bedroom, through its worst-textured nodes. A new node is therefore also
// connected to every node within link_radius_m of it (map frame) whose view it matches with at
// least link_min_matches positive matches. 0.5 m: two robot centres on either side of a wall
// (radius 0.25 m, walls >= 0.1 m thick) are at least 0.6 m apart, so a link never crosses one,
// and the visual check rejects a map pose that drifted next to another place.
// Cost: the look-up reads every node's pose (MapStore::ListNodes, no index on poses): a scan of
// the 10,000-node bench map's summary columns took 10-60 ms with the sqlite3 shell, plus one match
// (~8 ms) per node within the radius. Fine for the node adds of a teaching session; a map of
// 10,000+ nodes would want a pose index (not done).
struct StoreNodeOptions {
  double link_radius_m = 0.5;
  int link_min_matches = 20;  // the homing floor (sm::Params::homing_min_matches)
  // A node within this of the straight drive from the previous node to the new one (strictly
  // between them, map frame) is joined to the new one: the drive went through its place. In the
  // apartment the drive from node 12 to node 13 passes node 6, and without a 6-13 edge every
  // trip from 6 to the corridor's west end went east round 7 and 12 first (4.7 m more, where
  // people and contour following lost the robot). Only for a drive whose odometry path
  // (Effect::travelled_m) is at most (1 + pass_max_detour) x the straight line + pass_radius_m,
  // i.e. one that was that line. 0.25 m: the centres of two places on either side of a wall are
  // at least 0.6 m apart, so odometry would have to be 0.35 m off for a link through a wall. No
  // visual check: with one, node 13's bare view (218 features) did not see node 6 1.5 m away,
  // and the drive itself is the proof.
  double pass_radius_m = 0.25;
  double pass_max_detour = 0.1;
};

// Stores a node at e.pose (map frame) named e.name with `capture`'s features, connected to
// e.node when it is a node (kNoNode: the first node of a graph) and to the nearby nodes it sees
// (StoreNodeOptions), in one transaction. Returns the new id once committed; ENODATA (nothing
// written) when the view has fewer than kMinNodeFeatures features, EEXIST when the name is taken.
Result<uint32_t> StoreNode(storage::MapStore& store, const sm::Effect& e,
                           const NodeCapture& capture, const StoreNodeOptions& options = {});

// The answer to the store request: the state machine's kNodeStored command.
sm::Command NodeStoredCommand(uint32_t request_id, const Result<uint32_t>& stored);

// Eq. 3 over the bearings of `o` (the node matched from a view a little further on); writes the
// score and histogram to the node. The returned score is valid even when the write failed (the
// status says so in `write`).
struct ScoredNode {
  WaypointScore score;
  Status write;
};
ScoredNode ScoreNode(storage::MapStore& store, uint32_t id, const Observation& o);

// A taught node as loaded from the map file.
struct LoadedNode {
  uint32_t id = 0;
  std::string name;
  sm::Pose2 map_pose;
  double score = 0;
  // Positive matches of the view the score came from (the sum of its stored bearing histogram);
  // 0 when the node was never scored. Homing certifies arrival against it
  // (VisualInput::node_reference_matches).
  int32_t score_matches = 0;
  FeatureSet features;
};
struct LoadedGraph {
  std::vector<LoadedNode> nodes;
  std::vector<EdgeView> edges;
};
Result<LoadedGraph> LoadGraph(storage::MapStore& store);

// Views over loaded nodes (pointing into `nodes`).
std::vector<NodeView> ViewsOf(const std::vector<LoadedNode>& nodes);

}  // namespace omninav::services
