#include "daemon/services/panorama_features.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

namespace omninav::services {

Result<PanoramaFeatures> PanoramaFeatures::Create(const OmniCalibration& calibration) {
  auto u = Unwrapper::Create(calibration);
  if (!u.ok()) return u.status();
  auto e = FeatureExtractor::Create(FeatureOptions{});
  if (!e.ok()) return e.status();
  return PanoramaFeatures(std::move(*u), std::move(*e));
}

Result<FeatureSet> PanoramaFeatures::Extract(const cv::Mat& raw, double* mean_intensity) {
  if (Status s = unwrapper_.Unwrap(raw, pano_); !s.ok()) return s;
  const double mean = cv::mean(pano_)[0];
  const double gain = std::clamp(110.0 / std::max(mean, 1.0), 1.0, 4.0);
  if (std::fabs(gain - 1.0) > 0.05) pano_.convertTo(pano_, -1, gain, 0.0);
  if (mean_intensity) *mean_intensity = cv::mean(pano_)[0];
  return extractor_.Extract(pano_, unwrapper_.geometry());
}

}  // namespace omninav::services
