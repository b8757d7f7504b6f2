// StereoObstacleMapper: the obstacle thread's pipeline — rectified stereo pair -> disparity
// (OpenCV StereoSGBM) -> robot-frame points through the head's measured pan/tilt -> LocalGrid ->
// ObstacleSnapshot for the control thread.
//
// Thread-safety: one owner, the obstacle thread. Process() allocates only on the first frames
// (OpenCV buffers and the point vector grow to their steady size, then are reused). The daemon
// publishes Snapshot() through a Latest<ObstacleSnapshot>.
#pragma once

#include <opencv2/calib3d.hpp>
#include <opencv2/core/mat.hpp>

#include <vector>

#include "drivers/base/status.h"
#include "drivers/base/time.h"
#include "nav/obstacle/local_grid.h"
#include "nav/obstacle/obstacle_snapshot.h"
#include "nav/obstacle/pose2.h"
#include "nav/obstacle/stereo_geometry.h"

namespace omninav::obstacle {

struct DisparityParams {
  int min_disparity_px = 0;
  int num_disparities_px = 64;  // multiple of 16
  int block_size_px = 5;        // odd
  int uniqueness_ratio = 20;    // strict: low-texture floors otherwise yield false "obstacles"
  int speckle_window_px = 100;
  int speckle_range_px = 2;
  int disp12_max_diff_px = 1;
  int pre_filter_cap = 63;
  bool full_dp = false;  // StereoSGBM::MODE_HH (8 paths) instead of MODE_SGBM_3WAY
  // SGBM leaves the left image's first min + num disparities columns empty: their full search
  // would reach left of the right image. With this on, both images get that many black columns
  // on the left, so a pixel at column u keeps a disparity d <= u (its match lies inside the right
  // image) and anything larger, a match into the black, is dropped. On the robot's 320 px pair
  // this widens the view on the left from +31 to +41 degrees at 1 m (+37 at 0.5 m).
  bool recover_left_band = true;
  // The band's width: the left columns SGBM alone leaves empty (min + num disparities).
  int left_band_px() const {
    return (min_disparity_px > 0 ? min_disparity_px : 0) + num_disparities_px;
  }
  Status Validate() const;
};

struct StereoObstacleParams {
  DisparityParams disparity;
  int point_stride_px = 2;        // use every n-th pixel of the disparity
  double min_disparity_px = 1.0;  // smaller disparities (far or invalid) are dropped
  double max_range_m = 3.5;       // stereo is too coarse beyond
  GridParams grid;
  Status Validate() const;
};

// SGBM with the project's settings. Output: CV_32F disparity in pixels, <= 0 where invalid.
class DisparityComputer {
 public:
  explicit DisparityComputer(const DisparityParams& params);
  // left/right: rectified, same size, GRAY8 or BGR8.
  Status Compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity_px);

 private:
  DisparityParams params_;
  cv::Ptr<cv::StereoSGBM> sgbm_;
  cv::Mat gray_l_, gray_r_, padded_l_, padded_r_, raw_;
};

class StereoObstacleMapper {
 public:
  // Preconditions: calib.Validate() and params.Validate() are ok (checked at start-up).
  StereoObstacleMapper(const StereoCalibration& calib, const StereoHeadMount& mount,
                       const StereoObstacleParams& params);

  // One stereo frame taken at `stamp`, with the head at `head` and the robot at `odom`.
  Status Process(const cv::Mat& left, const cv::Mat& right, const HeadAngles& head,
                 const Pose2& odom, Timestamp stamp);
  // The same from a disparity image (CV_32F, px) — the simulator's ground truth, tests.
  Status ProcessDisparity(const cv::Mat& disparity_px, const HeadAngles& head, const Pose2& odom,
                          Timestamp stamp);

  ObstacleSnapshot Snapshot() const { return grid_.Snapshot(); }
  const LocalGrid& grid() const { return grid_; }
  const StereoObstacleParams& params() const { return params_; }
  const cv::Mat& disparity() const { return disparity_; }
  size_t last_point_count() const { return points_.size(); }

 private:
  StereoCalibration calib_;
  StereoHeadMount mount_;
  StereoObstacleParams params_;
  DisparityComputer disparity_computer_;
  LocalGrid grid_;
  cv::Mat disparity_;
  std::vector<Point3> points_;
};

}  // namespace omninav::obstacle
