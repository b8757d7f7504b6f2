// Test helper: deterministic textured panoramas drawn with OpenCV, and column rolls (a pure robot
// rotation shifts a panorama's columns).
#pragma once

#include <opencv2/imgproc.hpp>

namespace omninav::testing {

inline cv::Mat TexturedPanorama(int width, int height, uint64_t seed, int blobs = 220) {
  cv::Mat img(height, width, CV_8UC1, cv::Scalar(128));
  cv::RNG rng(seed);
  for (int i = 0; i < blobs; ++i) {
    const cv::Point c(rng.uniform(0, width), rng.uniform(0, height));
    const int r = rng.uniform(3, 14);
    const int shade = rng.uniform(0, 256);
    switch (rng.uniform(0, 3)) {
      case 0:
        cv::circle(img, c, r, cv::Scalar(shade), cv::FILLED, cv::LINE_AA);
        break;
      case 1:
        cv::rectangle(img, c, c + cv::Point(r, 2 * r / 3 + 2), cv::Scalar(shade), cv::FILLED);
        break;
      default:
        cv::line(img, c, c + cv::Point(rng.uniform(-2 * r, 2 * r), rng.uniform(-r, r)),
                 cv::Scalar(shade), 2, cv::LINE_AA);
    }
  }
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.8);
  return img;
}

// Rolls columns right by `shift` (wrapping): content at column x moves to x + shift.
inline cv::Mat RollColumns(const cv::Mat& img, int shift) {
  const int w = img.cols;
  shift = ((shift % w) + w) % w;
  cv::Mat out(img.size(), img.type());
  if (shift == 0) return img.clone();
  img.colRange(0, w - shift).copyTo(out.colRange(shift, w));
  img.colRange(w - shift, w).copyTo(out.colRange(0, shift));
  return out;
}

}  // namespace omninav::testing
