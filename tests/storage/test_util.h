// Helpers for the storage tests: temporary directories, synthetic nodes, file hashes.
#pragma once

#include <fcntl.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "storage/map_records.h"

namespace omninav::storage::testing {

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "omninav-storage-XXXXXX").string();
    path_ = ::mkdtemp(tmpl.data()) ? tmpl : std::string();
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// A node with `n` features whose descriptors are pseudo-random SIFT-like values (0..255).
inline NodeRecord MakeNode(uint32_t seed, int n, const std::string& name = "") {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  NodeRecord r;
  r.name = name;
  r.pose = {seed * 0.5, -1.0 * seed, 0.1 * seed};
  r.features.panorama_width_px = 720;
  r.features.panorama_height_px = 160;
  r.features.descriptors.create(n, 128, CV_32F);
  for (int i = 0; i < n; ++i) {
    Feature f;
    f.x_px = 720 * u(rng);
    f.y_px = 160 * u(rng);
    f.bearing_rad = 6.28f * u(rng) - 3.14f;
    f.elevation_rad = 0.3f * u(rng);
    f.scale = 1 + 10 * u(rng);
    f.response = 0.05f * u(rng);
    f.angle_deg = 360 * u(rng);
    f.octave = static_cast<int>(seed % 5) + i % 3;
    r.features.features.push_back(f);
    for (int k = 0; k < 128; ++k)
      r.features.descriptors.at<float>(i, k) = static_cast<float>(static_cast<int>(255 * u(rng)));
  }
  r.score = 3.5 + 0.01 * seed;
  r.histogram.assign(256, 0.f);
  for (int i = 0; i < 256; ++i)
    r.histogram[static_cast<size_t>(i)] = static_cast<float>((i * seed) % 7);
  r.panorama_png = {0x89, 'P', 'N', 'G', static_cast<uint8_t>(seed)};
  r.capture.lighting = seed % 2 ? "night" : "day";
  r.capture.mean_intensity = 100 + seed % 50;
  return r;
}

inline std::vector<uint8_t> ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
}

// FNV-1a 64 of a file's bytes plus its size: enough to tell "left exactly as it was".
inline uint64_t FileHash(const std::string& path) {
  uint64_t h = 1469598103934665603ull;
  for (uint8_t b : ReadAll(path)) h = (h ^ b) * 1099511628211ull;
  return h ^ (std::filesystem::exists(path) ? std::filesystem::file_size(path) : ~0ull);
}

inline void WriteAll(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

}  // namespace omninav::storage::testing
