// The records a map store holds: nodes (places), directed edges (odometry between places) and the
// node summaries used to list a map without loading its blobs.
//
// Units are in the names; poses are in the map's odometry frame (x east, y north, theta CCW from
// +x). An edge's (dx_m, dy_m, dtheta_rad) is the odometry difference from `from_node` to
// `to_node` expressed in the frame of `from_node` (what the robot drives along that edge).
//
// Thread-safety: plain values.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nav/vision/feature_set.h"

namespace omninav::storage {

struct Pose2 {
  double x_m = 0, y_m = 0, theta_rad = 0;
};

// How the panorama was captured, so a day-mapped node queried at night can be explained.
struct CaptureConditions {
  std::string lighting;           // e.g. "day", "night" (the simulator's light name) or "" unknown
  double mean_intensity = 0;      // mean grey level of the panorama, 0..255
  std::string extra_json = "{}";  // free-form (exposure, gain, camera serial ...), a JSON object
};

struct NodeRecord {
  int64_t id = 0;    // assigned by the store on insert; never reused after a removal
  std::string name;  // unique in a map; "" on insert means "node-<id>"
  int64_t created_unix_ms = 0;
  Pose2 pose;
  std::vector<uint8_t> panorama_png;  // may be empty (a node made from features only)
  FeatureSet features;                // features.size() rows of 128 CV_32F descriptors
  double score = 0;                   // waypoint score (entropy of matched bearings, Eq. 3)
  std::vector<float> histogram;       // the bearing histogram the score came from (e.g. 256 bins)
  CaptureConditions capture;
};

// A node without its blobs: what listing, planning and drawing need.
struct NodeSummary {
  int64_t id = 0;
  std::string name;
  int64_t created_unix_ms = 0;
  Pose2 pose;
  double score = 0;
  int64_t feature_count = 0;
  std::string lighting;
};

struct EdgeRecord {
  int64_t id = 0;  // assigned by the store
  int64_t from_node = 0;
  int64_t to_node = 0;
  double dx_m = 0, dy_m = 0, dtheta_rad = 0;
  double cost = 0;  // planning cost, >= 0 (default: driven distance in metres)
  bool blocked = false;
};

}  // namespace omninav::storage
