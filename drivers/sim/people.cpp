#include "drivers/sim/people.h"

#include <algorithm>
#include <cmath>
#include <deque>

namespace omninav::sim {
namespace {
constexpr double kCellM = 0.1;
constexpr double kMarginM = 0.05;  // extra clearance beyond the radius
constexpr double kAwayFromStartM = 1.5;
constexpr int kTries = 60;
}  // namespace

std::vector<PersonState> SteppedAsideFrom(std::vector<PersonState> people, Vec2 robot,
                                          double robot_radius_m, double person_radius_m) {
  const double reach = robot_radius_m + person_radius_m;
  for (PersonState& p : people) {
    const double dx = p.position.x - robot.x, dy = p.position.y - robot.y;
    const double d = std::hypot(dx, dy);
    if (d >= reach) continue;
    // Right on the robot's centre there is no "outward": step aside along +x (deterministic).
    const double ux = d > 1e-9 ? dx / d : 1.0, uy = d > 1e-9 ? dy / d : 0.0;
    p.position = {robot.x + ux * reach, robot.y + uy * reach};
  }
  return people;
}

PeopleSim::PeopleSim(const World& world, int count) : world_(world) {
  Init(count < 0 ? world.people.count : count, world.people.seed);
}

PeopleSim::PeopleSim(const World& world, int count, uint64_t seed) : world_(world) {
  Init(count < 0 ? world.people.count : count, seed);
}

void PeopleSim::Init(int count, uint64_t seed) {
  const Vec2 lo = world_.min_corner(), hi = world_.max_corner();
  const int nx = std::max(1, static_cast<int>((hi.x - lo.x) / kCellM));
  const int ny = std::max(1, static_cast<int>((hi.y - lo.y) / kCellM));
  const double need = world_.people.radius_m + kMarginM;
  auto center = [&](int i, int j) {
    return Vec2{lo.x + (i + 0.5) * kCellM, lo.y + (j + 0.5) * kCellM};
  };
  std::vector<uint8_t> ok(static_cast<size_t>(nx) * ny, 0), seen(ok.size(), 0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      ok[static_cast<size_t>(j) * nx + i] = world_.Clearance(center(i, j)) >= need;
  // Flood fill from the free cell nearest to the start pose.
  const Vec2 s{world_.start.x_m, world_.start.y_m};
  int best = -1;
  double best_d = 1e30;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const size_t k = static_cast<size_t>(j) * nx + i;
      const double d = Norm(center(i, j) - s);
      if (ok[k] && d < best_d) best_d = d, best = static_cast<int>(k);
    }
  if (best >= 0) {
    std::deque<int> q{best};
    seen[static_cast<size_t>(best)] = 1;
    while (!q.empty()) {
      const int k = q.front();
      q.pop_front();
      const int i = k % nx, j = k / nx;
      free_.push_back(center(i, j));
      const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
      for (int d = 0; d < 4; ++d) {
        const int a = i + di[d], b = j + dj[d];
        if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
        const size_t kk = static_cast<size_t>(b) * nx + a;
        if (ok[kk] && !seen[kk]) seen[kk] = 1, q.push_back(static_cast<int>(kk));
      }
    }
  }
  for (int p = 0; p < count; ++p) {
    Walker w{Rng{seed * 1000003ull + static_cast<uint64_t>(p) * 7919ull + 17}, {}};
    Vec2 at = s;
    for (int t = 0; t < 200 && !free_.empty(); ++t) {
      at = free_[static_cast<size_t>(w.rng.next() % free_.size())];
      if (Norm(at - s) >= kAwayFromStartM) break;
    }
    w.legs.push_back({0.0, 0.0, at, at});
    walkers_.push_back(std::move(w));
  }
}

void PeopleSim::Extend(Walker& w) {
  const Leg last = w.legs.back();
  const double pause = w.rng.range(0.5, 3.0);
  const double t0 = last.t1 + pause;
  for (int t = 0; t < kTries && !free_.empty(); ++t) {
    const Vec2 to = free_[static_cast<size_t>(w.rng.next() % free_.size())];
    const double d = Norm(to - last.b);
    if (d < 1.0) continue;
    if (!world_.SegmentClear(last.b, to, world_.people.radius_m)) continue;
    w.legs.push_back({t0, t0 + d / world_.people.speed_mps, last.b, to});
    return;
  }
  w.legs.push_back({t0, t0, last.b, last.b});  // nowhere to go from here: stand a while
}

std::vector<PersonState> PeopleSim::At(double t_s) {
  std::vector<PersonState> out;
  for (size_t p = 0; p < walkers_.size(); ++p) {
    Walker& w = walkers_[p];
    while (w.legs.back().t1 < t_s) Extend(w);
    // The leg in progress or the stop after it: the last leg whose start is <= t.
    auto it = std::upper_bound(w.legs.begin(), w.legs.end(), t_s,
                               [](double t, const Leg& l) { return t < l.t0; });
    const Leg& l = it == w.legs.begin() ? w.legs.front() : *(it - 1);
    Vec2 pos = l.b;
    if (t_s < l.t1 && l.t1 > l.t0) pos = l.a + (l.b - l.a) * ((t_s - l.t0) / (l.t1 - l.t0));
    out.push_back({pos, static_cast<int>(p)});
  }
  return out;
}

}  // namespace omninav::sim
