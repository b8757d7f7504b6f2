#include "nav/obstacle/stereo_obstacles.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace omninav::obstacle {

Status DisparityParams::Validate() const {
  if (num_disparities_px <= 0 || num_disparities_px % 16 != 0) {
    return Status::Invalid("stereo: num_disparities_px must be a positive multiple of 16");
  }
  if (block_size_px < 1 || block_size_px % 2 == 0) {
    return Status::Invalid("stereo: block_size_px must be odd and >= 1");
  }
  if (uniqueness_ratio < 0 || speckle_window_px < 0 || speckle_range_px < 0) {
    return Status::Invalid("stereo: negative SGBM filter setting");
  }
  return Status::Ok();
}

Status StereoObstacleParams::Validate() const {
  if (Status s = disparity.Validate(); !s.ok()) return s;
  if (point_stride_px < 1) return Status::Invalid("stereo: point_stride_px must be >= 1");
  if (!(max_range_m > 0)) return Status::Invalid("stereo: max_range_m must be > 0");
  return grid.Validate();
}

DisparityComputer::DisparityComputer(const DisparityParams& p) : params_(p) {
  const int cn = 1;  // SGBM runs on the grey images
  const int area = p.block_size_px * p.block_size_px;
  sgbm_ = cv::StereoSGBM::create(
      p.min_disparity_px, p.num_disparities_px, p.block_size_px, 8 * cn * area, 32 * cn * area,
      p.disp12_max_diff_px, p.pre_filter_cap, p.uniqueness_ratio, p.speckle_window_px,
      p.speckle_range_px, p.full_dp ? cv::StereoSGBM::MODE_HH : cv::StereoSGBM::MODE_SGBM_3WAY);
}

Status DisparityComputer::Compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& out) {
  if (left.empty() || right.empty()) return Status::Invalid("stereo: empty image");
  if (left.size() != right.size() || left.type() != right.type()) {
    return Status::Invalid("stereo: left and right differ in size or type");
  }
  auto to_gray = [](const cv::Mat& in, cv::Mat& g) -> bool {
    if (in.type() == CV_8UC1) {
      g = in;
    } else if (in.type() == CV_8UC3) {
      cv::cvtColor(in, g, cv::COLOR_BGR2GRAY);
    } else {
      return false;
    }
    return true;
  };
  if (!to_gray(left, gray_l_) || !to_gray(right, gray_r_)) {
    return Status::Invalid("stereo: images must be GRAY8 or BGR8");
  }
  // SGBM gives 16 x disparity in CV_16S; invalid pixels are (min_disparity - 1) * 16. With the
  // left band recovered (DisparityParams), both images are padded by the band and the result
  // cropped back; pad 0 is SGBM as OpenCV runs it.
  const int pad = params_.recover_left_band ? params_.left_band_px() : 0;
  cv::copyMakeBorder(gray_l_, padded_l_, 0, 0, pad, 0, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::copyMakeBorder(gray_r_, padded_r_, 0, 0, pad, 0, cv::BORDER_CONSTANT, cv::Scalar(0));
  sgbm_->compute(padded_l_, padded_r_, raw_);
  raw_(cv::Rect(pad, 0, gray_l_.cols, gray_l_.rows)).convertTo(out, CV_32F, 1.0 / 16.0);
  // A disparity beyond the column puts the match in the black padding, not in the right image.
  for (int y = 0; y < out.rows; ++y) {
    float* d = out.ptr<float>(y);
    for (int x = 0; x < std::min(pad, out.cols); ++x) {
      if (d[x] > static_cast<float>(x)) d[x] = static_cast<float>(params_.min_disparity_px - 1);
    }
  }
  return Status::Ok();
}

StereoObstacleMapper::StereoObstacleMapper(const StereoCalibration& calib,
                                           const StereoHeadMount& mount,
                                           const StereoObstacleParams& params)
    : calib_(calib),
      mount_(mount),
      params_(params),
      disparity_computer_(params.disparity),
      grid_(params.grid) {}

Status StereoObstacleMapper::Process(const cv::Mat& left, const cv::Mat& right,
                                     const HeadAngles& head, const Pose2& odom, Timestamp stamp) {
  if (left.cols != calib_.width_px || left.rows != calib_.height_px) {
    return Status::Invalid("stereo: frame is " + std::to_string(left.cols) + "x" +
                           std::to_string(left.rows) + ", calibration says " +
                           std::to_string(calib_.width_px) + "x" +
                           std::to_string(calib_.height_px));
  }
  if (Status s = disparity_computer_.Compute(left, right, disparity_); !s.ok()) return s;
  return ProcessDisparity(disparity_, head, odom, stamp);
}

Status StereoObstacleMapper::ProcessDisparity(const cv::Mat& disparity_px, const HeadAngles& head,
                                              const Pose2& odom, Timestamp stamp) {
  if (disparity_px.type() != CV_32F) return Status::Invalid("stereo: disparity must be CV_32F");
  DisparityToPoints(disparity_px, calib_, mount_, head, params_.point_stride_px,
                    params_.min_disparity_px, params_.max_range_m, points_);
  ViewCone view;
  view.origin = CameraOrigin(mount_, head);
  view.yaw_rad = head.pan_rad;
  // The left camera's horizontal half field of view (the pair's overlap is a bit narrower).
  view.half_angle_rad = std::atan2(0.5 * calib_.width_px, calib_.fx_px);
  view.max_range_m = params_.max_range_m;
  grid_.Integrate(points_.data(), points_.size(), odom, view, stamp);
  return Status::Ok();
}

}  // namespace omninav::obstacle
