// SIFT keypoints of a panorama with their bearing, elevation and scale (FeatureSet).
//
// Only the useful band is searched: elevations between band_min_elevation_rad (above the floor,
// whose tiles change with every step) and band_max_elevation_rad (below the ceiling). The band is
// cropped out before SIFT runs, which is also the cheapest speed-up: SIFT's cost is proportional
// to the pixels it sees (x4 for its internal upsampling). The panorama is periodic in bearing, so
// the band is padded with `wrap_margin_px` columns from the other end; keypoints in the padding
// are dropped, so features across the seam (by default the robot's nose) are found once, with
// whole descriptors.
//
// detection_scale < 1 runs SIFT on a downscaled band (0.5 cancels OpenCV's fixed 2x upsampling:
// OpenCV 4.6 has no switch for it); positions and sizes are mapped back to panorama pixels.
//
// Thread-safety: a FeatureExtractor holds a cv::SIFT; use one per thread. Extract() is not
// reentrant on the same object.
#pragma once

#include <opencv2/core/mat.hpp>
#include <opencv2/features2d.hpp>

#include "drivers/base/status.h"
#include "nav/vision/feature_set.h"
#include "nav/vision/panorama.h"

namespace omninav {

struct FeatureOptions {
  int max_features = 0;  // 0: all (OpenCV's nfeatures)
  int octave_layers = 3;
  double contrast_threshold = 0.04;
  double edge_threshold = 10.0;
  double sigma = 1.6;
  double band_min_elevation_rad = -0.30;
  double band_max_elevation_rad = 0.50;
  int wrap_margin_px = 16;
  double detection_scale = 1.0;  // (0, 1]
  double min_size_px = 0.0;      // drop keypoints smaller than this (in panorama px)
  // Stretch the band linearly so its 1st..99th intensity percentiles span 0..255 before SIFT.
  // SIFT's contrast threshold is absolute, so a dim scene (night: a third of the light) loses
  // most keypoints without it; a linear stretch leaves descriptors (normalised) unchanged.
  bool normalize_contrast = true;

  Status Validate() const;
};

class FeatureExtractor {
 public:
  static Result<FeatureExtractor> Create(const FeatureOptions& options = {});

  // panorama: CV_8UC1 of geometry's size. An empty or mis-sized panorama -> EINVAL. A panorama
  // with no texture gives an empty FeatureSet (ok; callers check size()).
  Result<FeatureSet> Extract(const cv::Mat& panorama, const PanoramaGeometry& geometry);

  const FeatureOptions& options() const { return options_; }

 private:
  FeatureOptions options_;
  cv::Ptr<cv::SIFT> sift_;
};

}  // namespace omninav
