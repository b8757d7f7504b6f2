// FeatureSet: the keypoints of one panorama, as stored in a map node and matched at run time.
//
// This is the contract between vision (which extracts it), homing (which uses bearing and scale),
// localization and storage (which index and persist it). Descriptors are SIFT: one row of 128
// CV_32F per feature, row i belonging to features[i].
//
// Thread-safety: plain value.
#pragma once

#include <opencv2/core/mat.hpp>

#include <vector>

namespace omninav {

struct Feature {
  float x_px = 0, y_px = 0;  // position in the panorama
  float bearing_rad = 0;     // robot frame, CCW from the nose, in (-pi, pi]
  float elevation_rad = 0;   // above the mirror's horizontal plane
  float scale = 0;           // SIFT keypoint size (grows as the robot approaches the landmark)
  float response = 0;
  float angle_deg = 0;  // SIFT orientation
  int octave = 0;       // SIFT octave (for octave-jump-robust scale ratios)
};

struct FeatureSet {
  std::vector<Feature> features;
  cv::Mat descriptors;  // features.size() x 128, CV_32F
  int panorama_width_px = 0;
  int panorama_height_px = 0;

  size_t size() const { return features.size(); }
  bool empty() const { return features.empty(); }
};

}  // namespace omninav
