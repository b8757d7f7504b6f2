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
// The first Create() sets the process's allocator to keep freed memory for reuse
// (scratch_memory.h): SIFT's per-frame pyramids would otherwise be page-faulted in every frame.
//
// Thread-safety: a FeatureExtractor holds a cv::SIFT; use one per thread. Extract() is not
// reentrant on the same object.
#pragma once

#include <opencv2/core/mat.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "drivers/base/status.h"
#include "nav/vision/feature_set.h"
#include "nav/vision/panorama.h"

namespace omninav {

struct FeatureOptions {
  int max_features = 0;  // 0: all (OpenCV's nfeatures)
  int octave_layers = 3;
  // OpenCV's units (divided by octave_layers inside). 0.03, not OpenCV's 0.04: after the contrast
  // normalisation below, the threshold is relative to the view's own contrast, and the plain
  // walls of small rooms need the weaker extrema (small world: 47 -> 50 matches a cell, RR 0.86
  // -> 0.90). 0.02 / 0.03 / 0.04 were measured on the small world and the office, 0.03 then on
  // every world (README "Vision and homing"); 0.02 costs 10 ms more per frame.
  double contrast_threshold = 0.03;
  double edge_threshold = 10.0;
  double sigma = 1.6;
  double band_min_elevation_rad = -0.30;
  double band_max_elevation_rad = 0.50;
  int wrap_margin_px = 16;
  double detection_scale = 1.0;  // (0, 1]
  double min_size_px = 0.0;      // drop keypoints smaller than this (in panorama px)
  // Contrast normalisation of the band before SIFT. SIFT's contrast threshold is absolute, so a
  // dim scene (night: a third of the light) loses most keypoints without it.
  //   kStretch: linear, the band's 1st..99th intensity percentiles span 0..255 (descriptors,
  //             being normalised, do not change; only detection does);
  //   kClahe:   contrast-limited adaptive histogram equalisation on tiles of about clahe_tile_px,
  //             for light that varies across the view (lamps at night light one wall and leave
  //             the next dim, which one global gain cannot fix). clahe_clip_limit bounds how far
  //             a flat tile's noise is amplified.
  // kClahe is the default: with it (and the IBVS defaults, contrast 0.03) the homing grids of
  // every world and variant measured had a lower AAE and median AE than with kStretch and
  // OpenCV's defaults (README "Vision and homing").
  enum class Contrast { kNone, kStretch, kClahe };
  Contrast contrast = Contrast::kClahe;
  double clahe_clip_limit = 2.0;
  int clahe_tile_px = 48;
  // RootSIFT (Arandjelovic & Zisserman 2012): L1-normalise each descriptor and take the square
  // root, so L2 matching compares Hellinger distances; the large gradient bins that lighting
  // changes inflate count for less. Stored and current features must use the same setting.
  bool root_sift = false;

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
  // Applies options_.contrast to `padded` (statistics from `band`, the unpadded rows).
  void NormalizeContrast(const cv::Mat& band, cv::Mat& padded);

  FeatureOptions options_;
  cv::Ptr<cv::SIFT> sift_;
  cv::Ptr<cv::CLAHE> clahe_;  // only for Contrast::kClahe
};

}  // namespace omninav
