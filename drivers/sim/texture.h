// Texture: an image with a physical size, mip-mapped, sampled by the renderers at metric (u, v)
// surface coordinates. Two kinds: photographs loaded from files (a picture hung on a wall, clamped
// to its rectangle, or a tiled base), and deterministic procedural patterns (plain, noise, stripes,
// tiles, wood, bricks) generated from a seed as a seamless tile.
//
// Surface coordinates: u runs along the surface (metres), v upwards (metres from the bottom). For
// the floor and ceiling u = x and v = y in the world. Level 0 is full resolution; each next level
// halves it (cv::pyrDown), so a renderer picks the level whose texel matches its pixel footprint
// and distant surfaces are low-passed like a real lens would, not aliased.
//
// Thread-safety: immutable after construction; Sample() may be called from any thread.
#pragma once

#include <opencv2/core/mat.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "drivers/base/status.h"

namespace omninav::sim {

enum class ProceduralKind { kPlain, kNoise, kStripes, kTiles, kWood, kBricks };

// Parses "plain", "noise", ...; nullopt-like false when unknown.
bool ParseProceduralKind(const std::string& name, ProceduralKind* out);
const char* ProceduralKindName(ProceduralKind kind);

struct ProceduralSpec {
  ProceduralKind kind = ProceduralKind::kPlain;
  uint64_t seed = 0;
  std::array<uint8_t, 3> rgb = {200, 200, 200};
  double tile_m = 2.0;          // period of the seamless tile
  double pixels_per_m = 256.0;  // level-0 resolution
};

class Texture {
 public:
  // `bgr` is CV_8UC3; it covers width_m x height_m. `wrap` tiles it, otherwise sampling clamps.
  Texture(cv::Mat bgr, double width_m, double height_m, bool wrap);

  static Texture Procedural(const ProceduralSpec& spec);

  int levels() const { return static_cast<int>(mips_.size()); }
  const cv::Mat& level(int i) const { return mips_[static_cast<size_t>(i)]; }
  double width_m() const { return width_m_; }
  double height_m() const { return height_m_; }
  bool wrap() const { return wrap_; }
  // log2 of level-0 texels per metre (the larger of the two axes): a renderer adds log2 of its
  // pixel footprint in metres to get the mip level.
  float log2_texels_per_m() const { return log2_tpm_; }

  // Nearest texel of level `lvl` at surface coordinates (u, v) in metres; BGR.
  const uint8_t* Sample(double u_m, double v_m, int lvl) const {
    const cv::Mat& m = mips_[static_cast<size_t>(lvl)];
    const double fu = u_m * inv_w_ * m.cols, fv = (1.0 - v_m * inv_h_) * m.rows;
    int x = static_cast<int>(fu), y = static_cast<int>(fv);
    x -= fu < x;  // floor for negative coordinates
    y -= fv < y;
    if (pow2_) {  // seamless procedural tiles: power-of-two sizes wrap with a mask
      x &= m.cols - 1;
      y &= m.rows - 1;
    } else if (wrap_) {
      x %= m.cols;
      if (x < 0) x += m.cols;
      y %= m.rows;
      if (y < 0) y += m.rows;
    } else {
      x = x < 0 ? 0 : (x >= m.cols ? m.cols - 1 : x);
      y = y < 0 ? 0 : (y >= m.rows ? m.rows - 1 : y);
    }
    return m.data + static_cast<size_t>(y) * m.step[0] + 3 * static_cast<size_t>(x);
  }
  // Mip level for a footprint of 2^log2_footprint_m metres per rendered pixel.
  int LevelFor(float log2_footprint_m) const {
    const float l = log2_footprint_m + log2_tpm_ + 0.5f;
    if (l <= 0) return 0;
    const int li = static_cast<int>(l);
    return li >= levels() ? levels() - 1 : li;
  }

 private:
  std::vector<cv::Mat> mips_;
  double width_m_, height_m_, inv_w_, inv_h_;
  bool wrap_;
  bool pow2_ = false;  // wrap_ and every level's sides are powers of two
  float log2_tpm_;
};

}  // namespace omninav::sim
