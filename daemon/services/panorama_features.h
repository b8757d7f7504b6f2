// PanoramaFeatures: a raw omnidirectional frame -> panorama -> SIFT features, the vision thread's
// per-frame work (nav/vision Unwrapper + FeatureExtractor). A dark panorama (night) is brought up
// toward mid grey by a gain of 1..4, as a camera's auto-exposure would, so it keeps the contrast
// SIFT needs (the same rule the roam bench's camera applies).
//
// Thread-safety: one object per thread (the extractor holds a cv::SIFT).
#pragma once

#include <opencv2/core/mat.hpp>

#include "drivers/base/status.h"
#include "drivers/camera/omni_calibration.h"
#include "nav/vision/feature_extractor.h"
#include "nav/vision/panorama.h"

namespace omninav::services {

class PanoramaFeatures {
 public:
  static Result<PanoramaFeatures> Create(const OmniCalibration& calibration);
  // `panorama` keeps the (gain-corrected) panorama; its mean grey level is `mean_intensity`.
  Result<FeatureSet> Extract(const cv::Mat& raw, double* mean_intensity = nullptr);
  const cv::Mat& panorama() const { return pano_; }

 private:
  PanoramaFeatures(Unwrapper u, FeatureExtractor e)
      : unwrapper_(std::move(u)), extractor_(std::move(e)) {}
  Unwrapper unwrapper_;
  FeatureExtractor extractor_;
  cv::Mat pano_;
};

}  // namespace omninav::services
