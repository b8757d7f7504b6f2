#include "drivers/sim/texture.h"

#include "drivers/sim/geometry.h"
#include "drivers/sim/rng.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace omninav::sim {
namespace {

// Seamless value noise: a `cells` x `cells` lattice of random values, smoothly interpolated with
// wrap-around, summed over `octaves` (each doubling the lattice) into [0, 1].
cv::Mat PeriodicNoise(int n, int cells, int octaves, Rng& rng) {
  cv::Mat acc(n, n, CV_32F, cv::Scalar(0));
  double amp = 1.0, total = 0.0;
  for (int o = 0; o < octaves; ++o, cells *= 2, amp *= 0.5) {
    std::vector<float> lattice(static_cast<size_t>(cells) * static_cast<size_t>(cells));
    for (auto& v : lattice) v = static_cast<float>(rng.uniform());
    for (int y = 0; y < n; ++y) {
      const double fy = static_cast<double>(y) * cells / n;
      const int y0 = static_cast<int>(fy) % cells, y1 = (y0 + 1) % cells;
      double ty = fy - std::floor(fy);
      ty = ty * ty * (3 - 2 * ty);
      float* row = acc.ptr<float>(y);
      for (int x = 0; x < n; ++x) {
        const double fx = static_cast<double>(x) * cells / n;
        const int x0 = static_cast<int>(fx) % cells, x1 = (x0 + 1) % cells;
        double tx = fx - std::floor(fx);
        tx = tx * tx * (3 - 2 * tx);
        auto at = [&](int xx, int yy) {
          return static_cast<double>(lattice[static_cast<size_t>(yy * cells + xx)]);
        };
        const double v = (at(x0, y0) * (1 - tx) + at(x1, y0) * tx) * (1 - ty) +
                         (at(x0, y1) * (1 - tx) + at(x1, y1) * tx) * ty;
        row[x] += static_cast<float>(amp * v);
      }
    }
    total += amp;
  }
  acc *= 1.0 / total;
  return acc;
}

cv::Vec3f Bgr(const std::array<uint8_t, 3>& rgb) {
  return {static_cast<float>(rgb[2]), static_cast<float>(rgb[1]), static_cast<float>(rgb[0])};
}

cv::Mat ToBgr8(const cv::Mat& f32c3) {
  cv::Mat out;
  f32c3.convertTo(out, CV_8UC3);  // saturates
  return out;
}

// Per-pixel multiplicative grain so that no procedural surface is perfectly flat unless "plain".
void AddGrain(cv::Mat& img, const cv::Mat& noise, float amount) {
  for (int y = 0; y < img.rows; ++y) {
    auto* p = img.ptr<cv::Vec3f>(y);
    const float* q = noise.ptr<float>(y);
    for (int x = 0; x < img.cols; ++x) p[x] *= 1.0f + amount * (q[x] - 0.5f);
  }
}

cv::Mat MakeNoise(int n, const ProceduralSpec& s, Rng& rng) {
  const cv::Mat big = PeriodicNoise(n, 4, 6, rng);
  const cv::Vec3f c = Bgr(s.rgb);
  cv::Mat img(n, n, CV_32FC3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) img.at<cv::Vec3f>(y, x) = c * (0.55f + 0.9f * big.at<float>(y, x));
  return img;
}

cv::Mat MakeStripes(int n, const ProceduralSpec& s, Rng& rng) {
  const cv::Vec3f c = Bgr(s.rgb);
  // Stripe boundaries across the tile: widths of 1.5-12 % of the tile, last one fills up.
  std::vector<int> edges = {0};
  while (edges.back() < n)
    edges.push_back(edges.back() + std::max(2, static_cast<int>(rng.range(0.015, 0.12) * n)));
  edges.back() = n;
  std::vector<cv::Vec3f> colors;
  for (size_t i = 0; i + 1 < edges.size(); ++i) {
    const float k = static_cast<float>(rng.range(0.55, 1.25));
    cv::Vec3f col = c * k;
    col[static_cast<int>(rng.next() % 3)] *= static_cast<float>(rng.range(0.8, 1.15));
    colors.push_back(col);
  }
  cv::Mat img(n, n, CV_32FC3);
  const cv::Mat fine = PeriodicNoise(n, 32, 2, rng);
  for (size_t i = 0; i + 1 < edges.size(); ++i)
    img.colRange(edges[i], edges[i + 1])
        .setTo(cv::Scalar(colors[i][0], colors[i][1], colors[i][2]));
  for (size_t i = 1; i + 1 < edges.size(); ++i)  // thin dark lines between stripes
    img.col(edges[i]).setTo(cv::Scalar(c[0] * 0.35f, c[1] * 0.35f, c[2] * 0.35f));
  AddGrain(img, fine, 0.12f);
  return img;
}

cv::Mat MakeTiles(int n, const ProceduralSpec& s, Rng& rng) {
  const cv::Vec3f c = Bgr(s.rgb);
  const int k = std::max(1, static_cast<int>(std::lround(s.tile_m / 0.3)));
  const cv::Mat speck = PeriodicNoise(n, 64, 2, rng);
  const cv::Mat cloud = PeriodicNoise(n, 8, 3, rng);
  std::vector<float> tone(static_cast<size_t>(k * k));
  for (auto& t : tone) t = static_cast<float>(rng.range(0.8, 1.12));
  const int grout = std::max(1, static_cast<int>(s.pixels_per_m * 0.005));
  cv::Mat img(n, n, CV_32FC3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int tx = x * k / n, ty = y * k / n;
      const int lx = x - tx * n / k, ly = y - ty * n / k;
      const bool g = lx < grout || ly < grout;
      img.at<cv::Vec3f>(y, x) =
          g ? c * 0.45f
            : c * (tone[static_cast<size_t>(ty * k + tx)] * (0.85f + 0.3f * cloud.at<float>(y, x)) *
                   (0.9f + 0.2f * speck.at<float>(y, x)));
    }
  return img;
}

cv::Mat MakeWood(int n, const ProceduralSpec& s, Rng& rng) {
  const cv::Vec3f c = Bgr(s.rgb);
  const int planks = std::max(1, static_cast<int>(std::lround(s.tile_m / 0.14)));
  const cv::Mat warp = PeriodicNoise(n, 4, 4, rng);
  const cv::Mat fine = PeriodicNoise(n, 64, 2, rng);
  std::vector<double> freq(static_cast<size_t>(planks)), phase(static_cast<size_t>(planks));
  std::vector<float> tone(static_cast<size_t>(planks));
  for (int i = 0; i < planks; ++i) {
    freq[static_cast<size_t>(i)] = std::round(rng.range(20, 45));  // grain lines per plank height
    phase[static_cast<size_t>(i)] = rng.range(0, 2 * kPi);
    tone[static_cast<size_t>(i)] = static_cast<float>(rng.range(0.8, 1.15));
  }
  cv::Mat img(n, n, CV_32FC3);
  for (int y = 0; y < n; ++y) {
    const int p = y * planks / n;
    const double local =
        static_cast<double>(y - p * n / planks) / (static_cast<double>(n) / planks);
    for (int x = 0; x < n; ++x) {
      const double w = warp.at<float>(y, x);
      const double g = std::sin(2 * kPi * (freq[static_cast<size_t>(p)] * local / 8 + 3 * w) +
                                phase[static_cast<size_t>(p)]);
      float k = tone[static_cast<size_t>(p)] * static_cast<float>(0.82 + 0.18 * g) *
                (0.92f + 0.16f * fine.at<float>(y, x));
      if (y - p * n / planks < 2) k *= 0.45f;  // seam between planks
      img.at<cv::Vec3f>(y, x) = c * k;
    }
  }
  return img;
}

cv::Mat MakeBricks(int n, const ProceduralSpec& s, Rng& rng) {
  const cv::Vec3f c = Bgr(s.rgb);
  const int cols = std::max(1, static_cast<int>(std::lround(s.tile_m / 0.25)));
  int rows = std::max(2, static_cast<int>(std::lround(s.tile_m / 0.075)));
  rows += rows % 2;  // half-brick offset must repeat
  const cv::Mat speck = PeriodicNoise(n, 64, 2, rng);
  std::vector<float> tone(static_cast<size_t>(cols * rows));
  for (auto& t : tone) t = static_cast<float>(rng.range(0.7, 1.2));
  const int mortar = std::max(1, static_cast<int>(s.pixels_per_m * 0.01));
  const cv::Vec3f mortar_c(200, 200, 195);
  cv::Mat img(n, n, CV_32FC3);
  for (int y = 0; y < n; ++y) {
    const int r = y * rows / n;
    const int ly = y - r * n / rows;
    for (int x = 0; x < n; ++x) {
      const int xs = (x + (r % 2) * n / (2 * cols)) % n;
      const int b = xs * cols / n;
      const int lx = xs - b * n / cols;
      img.at<cv::Vec3f>(y, x) = (lx < mortar || ly < mortar)
                                    ? mortar_c * (0.85f + 0.2f * speck.at<float>(y, x))
                                    : c * (tone[static_cast<size_t>(r * cols + b)] *
                                           (0.85f + 0.3f * speck.at<float>(y, x)));
    }
  }
  return img;
}

}  // namespace

bool ParseProceduralKind(const std::string& name, ProceduralKind* out) {
  static const std::pair<const char*, ProceduralKind> kNames[] = {
      {"plain", ProceduralKind::kPlain},     {"noise", ProceduralKind::kNoise},
      {"stripes", ProceduralKind::kStripes}, {"tiles", ProceduralKind::kTiles},
      {"wood", ProceduralKind::kWood},       {"bricks", ProceduralKind::kBricks}};
  for (const auto& [n, k] : kNames)
    if (name == n) {
      *out = k;
      return true;
    }
  return false;
}

const char* ProceduralKindName(ProceduralKind kind) {
  switch (kind) {
    case ProceduralKind::kPlain:
      return "plain";
    case ProceduralKind::kNoise:
      return "noise";
    case ProceduralKind::kStripes:
      return "stripes";
    case ProceduralKind::kTiles:
      return "tiles";
    case ProceduralKind::kWood:
      return "wood";
    case ProceduralKind::kBricks:
      return "bricks";
  }
  return "?";
}

Texture::Texture(cv::Mat bgr, double width_m, double height_m, bool wrap)
    : width_m_(width_m),
      height_m_(height_m),
      inv_w_(1.0 / width_m),
      inv_h_(1.0 / height_m),
      wrap_(wrap) {
  mips_.push_back(std::move(bgr));
  while (mips_.back().cols > 4 && mips_.back().rows > 4) {
    cv::Mat next;
    cv::pyrDown(mips_.back(), next, cv::Size(), wrap ? cv::BORDER_WRAP : cv::BORDER_REFLECT_101);
    mips_.push_back(next);
  }
  auto is_pow2 = [](int v) { return v > 0 && (v & (v - 1)) == 0; };
  pow2_ = wrap;
  for (const auto& m : mips_) pow2_ = pow2_ && is_pow2(m.cols) && is_pow2(m.rows);
  const double tpm = std::max(mips_[0].cols / width_m, mips_[0].rows / height_m);
  log2_tpm_ = static_cast<float>(std::log2(tpm));
}

Texture Texture::Procedural(const ProceduralSpec& spec) {
  const int n =
      std::clamp(static_cast<int>(std::lround(spec.tile_m * spec.pixels_per_m)), 16, 1024);
  Rng rng{spec.seed * 0x2545F4914F6CDD1Dull + static_cast<uint64_t>(spec.kind) + 1};
  cv::Mat img;
  switch (spec.kind) {
    case ProceduralKind::kPlain: {
      const cv::Vec3f c = Bgr(spec.rgb);
      img = cv::Mat(n, n, CV_32FC3, cv::Scalar(c[0], c[1], c[2]));
      break;
    }
    case ProceduralKind::kNoise:
      img = MakeNoise(n, spec, rng);
      break;
    case ProceduralKind::kStripes:
      img = MakeStripes(n, spec, rng);
      break;
    case ProceduralKind::kTiles:
      img = MakeTiles(n, spec, rng);
      break;
    case ProceduralKind::kWood:
      img = MakeWood(n, spec, rng);
      break;
    case ProceduralKind::kBricks:
      img = MakeBricks(n, spec, rng);
      break;
  }
  return Texture(ToBgr8(img), spec.tile_m, spec.tile_m, /*wrap=*/true);
}

}  // namespace omninav::sim
