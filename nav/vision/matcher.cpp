#include "nav/vision/matcher.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace omninav {
namespace {

Status CheckDescriptors(const FeatureSet& s, const char* which) {
  if (s.descriptors.rows != static_cast<int>(s.features.size()))
    return Status::Invalid(std::string("match: ") + which + " has " +
                           std::to_string(s.features.size()) + " features but " +
                           std::to_string(s.descriptors.rows) + " descriptor rows");
  if (!s.features.empty() && (s.descriptors.cols != 128 || s.descriptors.type() != CV_32F))
    return Status::Invalid(std::string("match: ") + which +
                           " descriptors must be N x 128 CV_32F (SIFT)");
  return Status::Ok();
}

}  // namespace

Result<std::vector<FeatureMatch>> MatchFeatures(const FeatureSet& current,
                                                const FeatureSet& reference,
                                                const MatchOptions& options) {
  if (!(options.lowe_ratio > 0 && options.lowe_ratio <= 1))
    return Status::Invalid("match: lowe_ratio must be in (0, 1]");
  if (Status s = CheckDescriptors(current, "current"); !s.ok()) return s;
  if (Status s = CheckDescriptors(reference, "reference"); !s.ok()) return s;
  std::vector<FeatureMatch> out;
  if (current.empty() || reference.empty()) return out;

  // Squared distances |a|^2 + |b|^2 - 2 a.b for every pair, from one matrix product. Eigen's
  // GEMM, not cv::gemm: OpenCV's fallback GEMM (no BLAS in this build) took 27 ms for 628 x 628
  // SIFT descriptors, a fifth of the vision step; Eigen's blocked, vectorised kernel takes a few.
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const cv::Mat a =
      current.descriptors.isContinuous() ? current.descriptors : current.descriptors.clone();
  const cv::Mat b =
      reference.descriptors.isContinuous() ? reference.descriptors : reference.descriptors.clone();
  const int na = a.rows, nb = b.rows;
  const Eigen::Map<const RowMajor> ea(a.ptr<float>(), na, a.cols);
  const Eigen::Map<const RowMajor> eb(b.ptr<float>(), nb, b.cols);
  RowMajor dot(na, nb);
  dot.noalias() = -2.0f * (ea * eb.transpose());
  const Eigen::VectorXf a2 = ea.rowwise().squaredNorm();
  const Eigen::VectorXf b2 = eb.rowwise().squaredNorm();

  std::vector<int> best_for_ref(nb, -1);
  std::vector<float> best_for_ref_d(nb, std::numeric_limits<float>::max());
  std::vector<int> best_for_cur(na, -1);
  std::vector<float> d1(na, std::numeric_limits<float>::max()),
      d2(na, std::numeric_limits<float>::max());
  for (int i = 0; i < na; ++i) {
    const float* row = dot.data() + static_cast<ptrdiff_t>(i) * nb;
    const float ai = a2[i];
    for (int j = 0; j < nb; ++j) {
      const float d = std::max(0.0f, ai + b2[j] + row[j]);
      if (d < d1[i]) {
        d2[i] = d1[i];
        d1[i] = d;
        best_for_cur[i] = j;
      } else if (d < d2[i]) {
        d2[i] = d;
      }
      if (d < best_for_ref_d[j]) {
        best_for_ref_d[j] = d;
        best_for_ref[j] = i;
      }
    }
  }
  const double ratio2 = options.lowe_ratio * options.lowe_ratio;  // squared distances
  for (int i = 0; i < na; ++i) {
    const int j = best_for_cur[i];
    if (j < 0) continue;
    // With a single reference feature there is no second neighbour: the ratio test cannot
    // judge, so only the cross-check decides.
    if (nb > 1 && !(static_cast<double>(d1[i]) < ratio2 * static_cast<double>(d2[i]))) continue;
    if (options.cross_check && best_for_ref[j] != i) continue;
    out.push_back({i, j, std::sqrt(d1[i])});
  }
  return out;
}

double MatchingRatio(size_t positive_matches, size_t reference_features) {
  if (reference_features == 0) return 0.0;
  return std::min(1.0,
                  static_cast<double>(positive_matches) / static_cast<double>(reference_features));
}

}  // namespace omninav
