#include "nav/vision/feature_extractor.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "nav/vision/scratch_memory.h"

namespace omninav {
namespace {

// 1st and 99th intensity percentiles of an 8-bit image.
void Percentiles(const cv::Mat& img, int& lo, int& hi) {
  int hist[256] = {};
  for (int y = 0; y < img.rows; ++y) {
    const uchar* row = img.ptr<uchar>(y);
    for (int x = 0; x < img.cols; ++x) ++hist[row[x]];
  }
  const long total = static_cast<long>(img.rows) * img.cols;
  long acc = 0;
  lo = 0;
  hi = 255;
  for (int v = 0; v < 256; ++v) {
    acc += hist[v];
    if (acc <= total / 100) lo = v;
    if (acc < total - total / 100) hi = v + 1;
  }
  hi = std::min(hi, 255);
}

// In place: each row L1-normalised, then square-rooted (RootSIFT).
void RootSift(cv::Mat& descriptors) {
  for (int r = 0; r < descriptors.rows; ++r) {
    float* d = descriptors.ptr<float>(r);
    double sum = 0;
    for (int c = 0; c < descriptors.cols; ++c) sum += std::abs(static_cast<double>(d[c]));
    if (!(sum > 0)) continue;  // an all-zero descriptor stays zero
    for (int c = 0; c < descriptors.cols; ++c)
      d[c] = static_cast<float>(std::sqrt(std::abs(static_cast<double>(d[c])) / sum));
  }
}

}  // namespace

Status FeatureOptions::Validate() const {
  if (max_features < 0) return Status::Invalid("features: max_features must be >= 0");
  if (octave_layers < 1 || octave_layers > 8)
    return Status::Invalid("features: octave_layers must be in [1, 8]");
  if (!(contrast_threshold > 0) || !(edge_threshold > 0) || !(sigma > 0))
    return Status::Invalid("features: thresholds and sigma must be positive");
  if (!(band_max_elevation_rad > band_min_elevation_rad))
    return Status::Invalid("features: need band_min_elevation_rad < band_max_elevation_rad");
  if (wrap_margin_px < 0) return Status::Invalid("features: wrap_margin_px must be >= 0");
  if (!(detection_scale > 0 && detection_scale <= 1))
    return Status::Invalid("features: detection_scale must be in (0, 1]");
  if (contrast == Contrast::kClahe && (!(clahe_clip_limit > 0) || clahe_tile_px < 8))
    return Status::Invalid("features: CLAHE needs clip_limit > 0 and tiles >= 8 px");
  return Status::Ok();
}

Result<FeatureExtractor> FeatureExtractor::Create(const FeatureOptions& options) {
  if (Status s = options.Validate(); !s.ok()) return s;
  // SIFT's pyramids are allocated and freed on every frame: keep that memory mapped
  // (scratch_memory.h says why and what it costs).
  KeepFreedMemoryForReuse();
  FeatureExtractor f;
  f.options_ = options;
  f.sift_ = cv::SIFT::create(options.max_features, options.octave_layers,
                             options.contrast_threshold, options.edge_threshold, options.sigma);
  if (f.sift_.empty()) return Status::Invalid("features: cv::SIFT::create failed");
  if (options.contrast == FeatureOptions::Contrast::kClahe)
    f.clahe_ = cv::createCLAHE(options.clahe_clip_limit);
  return f;
}

void FeatureExtractor::NormalizeContrast(const cv::Mat& band, cv::Mat& padded) {
  switch (options_.contrast) {
    case FeatureOptions::Contrast::kNone:
      return;
    case FeatureOptions::Contrast::kStretch: {
      int lo = 0, hi = 255;
      Percentiles(band, lo, hi);
      if (hi - lo >= 4) padded.convertTo(padded, CV_8U, 255.0 / (hi - lo), -255.0 * lo / (hi - lo));
      return;
    }
    case FeatureOptions::Contrast::kClahe: {
      // On the padded band, so the seam's padding sees the same tiles as a feature inside.
      const int tx = std::max(1, static_cast<int>(std::lround(static_cast<double>(padded.cols) /
                                                              options_.clahe_tile_px)));
      const int ty = std::max(1, static_cast<int>(std::lround(static_cast<double>(padded.rows) /
                                                              options_.clahe_tile_px)));
      clahe_->setTilesGridSize(cv::Size(tx, ty));
      cv::Mat eq;
      clahe_->apply(padded, eq);
      padded = eq;
      return;
    }
  }
}

Result<FeatureSet> FeatureExtractor::Extract(const cv::Mat& panorama,
                                             const PanoramaGeometry& geometry) {
  if (panorama.empty()) return Status::Invalid("features: empty panorama");
  if (panorama.type() != CV_8UC1) return Status::Invalid("features: panorama must be CV_8UC1");
  if (panorama.cols != geometry.width_px || panorama.rows != geometry.height_px)
    return Status::Invalid("features: panorama size does not match its geometry");

  FeatureSet out;
  out.panorama_width_px = panorama.cols;
  out.panorama_height_px = panorama.rows;
  out.descriptors = cv::Mat(0, 128, CV_32F);

  // Band rows, with a few rows of context so keypoints at the band edge get whole descriptors.
  constexpr int kContextRows = 8;
  const double row_top = geometry.RowForElevation(options_.band_max_elevation_rad);
  const double row_bottom = geometry.RowForElevation(options_.band_min_elevation_rad);
  const int y0 = std::clamp(static_cast<int>(std::floor(row_top)) - kContextRows, 0, panorama.rows);
  const int y1 =
      std::clamp(static_cast<int>(std::ceil(row_bottom)) + kContextRows + 1, 0, panorama.rows);
  if (y1 - y0 < 16) return out;  // band outside this panorama: nothing to find

  const int w = panorama.cols;
  const int m = std::min(options_.wrap_margin_px, w / 2);
  cv::Mat band = panorama.rowRange(y0, y1);
  cv::Mat padded(band.rows, w + 2 * m, CV_8UC1);
  band.copyTo(padded.colRange(m, m + w));
  if (m > 0) {
    band.colRange(w - m, w).copyTo(padded.colRange(0, m));
    band.colRange(0, m).copyTo(padded.colRange(m + w, 2 * m + w));
  }
  NormalizeContrast(band, padded);
  cv::Mat input = padded;
  const double k = options_.detection_scale;
  if (k < 1.0) cv::resize(padded, input, cv::Size(), k, k, cv::INTER_AREA);

  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  sift_->detectAndCompute(input, cv::noArray(), keypoints, descriptors);

  out.features.reserve(keypoints.size());
  std::vector<int> keep;
  keep.reserve(keypoints.size());
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const cv::KeyPoint& kp = keypoints[i];
    const double xp = static_cast<double>(kp.pt.x) / k, yp = static_cast<double>(kp.pt.y) / k;
    const double x = xp - m, y = yp + y0;
    if (x < 0 || x >= w) continue;  // in the wrap padding: its twin inside is kept
    const double elevation = geometry.ElevationForRow(y);
    if (elevation < options_.band_min_elevation_rad || elevation > options_.band_max_elevation_rad)
      continue;
    const double size = static_cast<double>(kp.size) / k;
    if (size < options_.min_size_px) continue;
    Feature f;
    f.x_px = static_cast<float>(x);
    f.y_px = static_cast<float>(y);
    f.bearing_rad = static_cast<float>(geometry.BearingForColumn(x));
    f.elevation_rad = static_cast<float>(elevation);
    f.scale = static_cast<float>(size);
    f.response = kp.response;
    f.angle_deg = kp.angle;
    // OpenCV packs the octave into the low byte as a signed char; a downscaled input shifts it.
    const int octave = static_cast<signed char>(kp.octave & 0xff);
    f.octave = octave - static_cast<int>(std::lround(std::log2(k)));
    out.features.push_back(f);
    keep.push_back(static_cast<int>(i));
  }
  out.descriptors = cv::Mat(static_cast<int>(keep.size()), 128, CV_32F);
  for (size_t r = 0; r < keep.size(); ++r)
    descriptors.row(keep[r]).copyTo(out.descriptors.row(static_cast<int>(r)));
  if (options_.root_sift) RootSift(out.descriptors);
  return out;
}

}  // namespace omninav
