// Acceptance: the paper's rule — accept the best node only if r_second / r_best <= 0.7 — made safe
// for the small counts a dense map gives.
//
// Why the point ratios are not enough. r = positive matches / the node's features is a binomial
// proportion estimated from a few dozen counts (night views give 90-130 features and 9-35
// positives). Two nodes that are equally good (neighbours 0.2-0.4 m apart) then differ by chance:
// with ~15 positives each, two counts drawn alike pass r_second / r_best <= 0.7 about 40 % of
// the time. That is how wrong nodes were accepted in session 3/5 benchmarks: 14 positives against
// the true node's 9 (0.61), a node of 57 features with 15 positives against one of 115 with 20
// (0.66, the "better" node had fewer positives), and, when the true node had no features at all
// (a dark view), one neighbour with 24 positives over another with 21 (0.61).
// So the rule is applied to the ratios' pessimistic ends: the Wilson score interval of each
// proportion at `confidence_z` standard errors (1 by default), r_best at its lower bound and
// r_second at its upper bound. The rule itself and its 0.7 are the paper's; a clear winner still
// passes, a winner by noise does not. Wilson rather than p +- z * sqrt(p (1 - p) / n): it stays
// inside [0, 1] and gives 0 positives out of n an upper bound above 0 (z^2 / (n + z^2)), so "the
// second node matched nothing" still leaves room for chance.
//
// A node too poor to be matched: with fewer than `min_node_features` features its ratio is a
// ratio of tiny numbers (10 of 14 looks like 0.7), and such views are degenerate (in the
// simulated worlds: a person standing over the camera, a blank wall at arm's length; real views
// there have 100-250). It can be ranked and reported as a candidate, never accepted.
// `min_positive_matches` stays as the absolute floor on the evidence of the accepted node.
//
// Thread-safety: pure functions; any thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace omninav::localization {

struct Candidate {
  int64_t node = 0;
  double ratio = 0;  // matching ratio r (positives / node_features)
  int positive_matches = 0;
  int node_features = 0;
  float bow_score = 0;
  double rotation_rad = 0;  // current heading minus the node's heading (from the inliers)
};

struct AcceptanceOptions {
  double accept_ratio = 0.7;      // r_second / r_best must not exceed this (paper)
  int min_positive_matches = 12;  // below this the best node is not trusted either
  // Below this a node's ratio is not a measurement (see above). 30: the measured views below it
  // are the degenerate ones, and at 30 features the Wilson interval of a typical r = 0.2 is
  // already +- 0.07 (a third of r).
  int min_node_features = 30;
  double confidence_z = 1.0;  // standard errors of the ratios' bounds; 0: the point ratios
};

struct Acceptance {
  bool accepted = false;
  double second_over_best = 0;        // point ratios r_second / r_best (0 when r_best is 0)
  double second_over_best_bound = 0;  // upper(r_second) / lower(r_best), what the rule judged
  std::string reason;
};

// Wilson score bound of the proportion positives / trials at z standard errors: the upper one
// if `upper`, else the lower one. 0 trials: 0 (nothing measured).
double RatioBound(size_t positives, size_t trials, double z, bool upper);

// `ranked`: candidates best first (by ratio). The best is accepted only if it has enough features
// and positives and upper(r_second) / lower(r_best) <= accept_ratio; with one candidate r_second
// is 0 (its upper bound 0 too: no other node was matched). The reason says why in words.
Acceptance Decide(const std::vector<Candidate>& ranked, const AcceptanceOptions& options);

}  // namespace omninav::localization
