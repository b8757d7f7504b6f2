// Deterministic camera test frames whose index can be read back from the pixels, so a test can
// tell which written frame a captured one is even when the driver skipped some.
#pragma once

#include <cstdint>
#include <random>

#include <opencv2/core.hpp>

namespace omninav::testing {

// BGR frame `index` of a sequence: a gradient, seeded noise, and the index in the first row
// (8 pixels, one byte each in all three channels, so YUYV round trips keep it readable).
inline cv::Mat TestPattern(int width, int height, uint32_t index) {
  cv::Mat img(height, width, CV_8UC3);
  std::mt19937 rng(1234u + index);
  // Smooth ramps whose phase moves a lot from one index to the next (so lossy round trips can
  // still tell neighbours apart), plus a little seeded noise (so exact round trips are exact).
  for (int y = 0; y < height; ++y) {
    auto* row = img.ptr<cv::Vec3b>(y);
    for (int x = 0; x < width; ++x) {
      const auto noise = static_cast<int>(rng() % 8);
      const int i = static_cast<int>(index);
      row[x] = cv::Vec3b(static_cast<uint8_t>((x / 3 + i * 53 + noise) & 0xff),
                         static_cast<uint8_t>((y / 2 + i * 97 + noise) & 0xff),
                         static_cast<uint8_t>(((x + y) / 5 + i * 29 + noise) & 0xff));
    }
  }
  // The index in 16 wide blocks: 4 bytes, each byte as 16x4 pixels of grey, sturdy under
  // chroma subsampling and JPEG.
  for (int b = 0; b < 4; ++b) {
    const auto v = static_cast<uint8_t>((index >> (8 * b)) & 0xff);
    img(cv::Rect(b * 16, 0, 16, 4)).setTo(cv::Scalar(v, v, v));
  }
  return img;
}

// Reads the index back (from BGR, or from the Y channel of YUYV given as CV_8UC2).
inline uint32_t PatternIndex(const cv::Mat& img) {
  uint32_t index = 0;
  for (int b = 0; b < 4; ++b) {
    int v = 0;
    if (img.type() == CV_8UC3)
      v = img.at<cv::Vec3b>(2, b * 16 + 8)[1];
    else if (img.type() == CV_8UC2)
      v = img.at<cv::Vec2b>(2, b * 16 + 8)[0];
    index |= static_cast<uint32_t>(v & 0xff) << (8 * b);
  }
  return index;
}

}  // namespace omninav::testing
