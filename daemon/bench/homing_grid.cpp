#include "daemon/bench/homing_grid.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <thread>

#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/people.h"
#include "nav/vision/angles.h"

namespace omninav::bench {

namespace {

// True when no wall crosses the sight line a-b. Furniture is lower than the mirror and does not
// hide the room behind it; walls do. Vardy's database is one room: homing to a snapshot in
// another room is not what the grid measures, so cells behind walls are left out.
bool WallsClear(const sim::World& world, sim::Vec2 a, sim::Vec2 b) {
  for (const sim::Wall& w : world.walls) {
    const auto hit = sim::RaySegment(a, b - a, w.from, w.to);
    if (hit && hit->t < 1.0) return false;
  }
  return true;
}

}  // namespace

void GridSpec::CellPosition(int c, int r, double& x, double& y) const {
  const double ch = std::cos(heading_rad), sh = std::sin(heading_rad);
  x = origin_x_m + spacing_m * (c * ch - r * sh);
  y = origin_y_m + spacing_m * (c * sh + r * ch);
}

std::vector<char> ReachableCells(const sim::World& world, const GridSpec& g, double radius) {
  const size_t n = static_cast<size_t>(g.cols) * static_cast<size_t>(g.rows);
  std::vector<char> free(n, 0), out(n, 0);
  auto idx = [&](int c, int r) { return static_cast<size_t>(r) * g.cols + c; };
  auto pos = [&](int c, int r) {
    sim::Vec2 p;
    g.CellPosition(c, r, p.x, p.y);
    return p;
  };
  const sim::Vec2 ref = pos(g.ref_c, g.ref_r);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      free[idx(c, r)] = world.Clearance(pos(c, r)) >= radius && WallsClear(world, ref, pos(c, r));
  if (g.ref_c < 0 || g.ref_r < 0 || g.ref_c >= g.cols || g.ref_r >= g.rows ||
      !free[idx(g.ref_c, g.ref_r)])
    return out;
  // Flood from the reference with straight steps a robot can drive.
  std::vector<std::pair<int, int>> stack = {{g.ref_c, g.ref_r}};
  out[idx(g.ref_c, g.ref_r)] = 1;
  while (!stack.empty()) {
    auto [c, r] = stack.back();
    stack.pop_back();
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        const int nc = c + dc, nr = r + dr;
        if ((dc == 0 && dr == 0) || nc < 0 || nr < 0 || nc >= g.cols || nr >= g.rows) continue;
        if (!free[idx(nc, nr)] || out[idx(nc, nr)]) continue;
        if (!world.SegmentClear(pos(c, r), pos(nc, nr), radius * 0.5)) continue;
        out[idx(nc, nr)] = 1;
        stack.push_back({nc, nr});
      }
  }
  return out;
}

GridSpec AutoPlaceGrid(const sim::World& world, GridSpec g, double radius) {
  const sim::Vec2 lo = world.min_corner(), hi = world.max_corner();
  const sim::Vec2 start{world.start.x_m, world.start.y_m};
  constexpr double kStep = 0.15;
  struct Candidate {
    GridSpec g;
    int free = 0;
    double dist = 0;
  };
  std::vector<Candidate> cands;
  for (double heading : {0.0, kPi / 2}) {
    GridSpec t = g;
    t.heading_rad = heading;
    for (double ox = lo.x - 6; ox <= hi.x + 6; ox += kStep) {
      for (double oy = lo.y - 6; oy <= hi.y + 6; oy += kStep) {
        t.origin_x_m = ox;
        t.origin_y_m = oy;
        double cx, cy, x0, y0, x1, y1;
        t.CellPosition(0, 0, x0, y0);
        t.CellPosition(t.cols - 1, t.rows - 1, x1, y1);
        if (std::min(x0, x1) < lo.x || std::max(x0, x1) > hi.x || std::min(y0, y1) < lo.y ||
            std::max(y0, y1) > hi.y)
          continue;
        // Quick count on a coarse subsample (every other cell) before the exact flood fill.
        int free = 0;
        t.CellPosition(t.ref_c, t.ref_r, cx, cy);
        for (int r = 0; r < t.rows; r += 2)
          for (int c = 0; c < t.cols; c += 2) {
            double x, y;
            t.CellPosition(c, r, x, y);
            free += world.Clearance({x, y}) >= radius && WallsClear(world, {cx, cy}, {x, y});
          }
        cands.push_back({t, free, std::hypot(cx - start.x, cy - start.y)});
      }
    }
  }
  if (cands.empty()) return g;
  // Near the start pose (where a map begins, and the room a robot lives in) and big: a metre
  // closer is worth 10 cells. The coarse count samples a quarter of the cells.
  constexpr double kCellsPerMetre = 10.0;
  auto coarse_score = [&](const Candidate& c) { return 4.0 * c.free - kCellsPerMetre * c.dist; };
  std::sort(cands.begin(), cands.end(), [&](const Candidate& a, const Candidate& b) {
    return coarse_score(a) > coarse_score(b);
  });
  Candidate best = cands.front();
  double best_score = -1e18;
  for (size_t i = 0; i < std::min<size_t>(cands.size(), 60); ++i) {
    const auto reach = ReachableCells(world, cands[i].g, radius);
    const double score = static_cast<double>(std::count(reach.begin(), reach.end(), 1)) -
                         kCellsPerMetre * cands[i].dist;
    if (score > best_score) {
      best_score = score;
      best = cands[i];
    }
  }
  return best.g;
}

Result<GridViews> RenderGrid(const sim::World& world, const OmniCalibration& calibration,
                             const GridSpec& grid, const std::vector<char>& present,
                             const Condition& cond, const VisualHomingOptions& options, int threads,
                             int keep_panorama_of) {
  if (!world.lights.count(cond.light))
    return Status::Invalid("homing: world has no light '" + cond.light + "'");
  const auto t0 = std::chrono::steady_clock::now();
  const int n = grid.cols * grid.rows;
  GridViews views;
  views.cells.resize(static_cast<size_t>(n));
  // People and rolls are drawn up front so the result does not depend on the thread count.
  std::vector<std::vector<sim::PersonState>> people(static_cast<size_t>(n));
  std::vector<double> roll(static_cast<size_t>(n), 0.0);
  sim::Rng rng{cond.seed * 7919u + 17u};
  std::optional<sim::PeopleSim> walkers;
  if (cond.people > 0) walkers.emplace(world, cond.people, cond.seed);
  const int ref_idx = grid.ref_r * grid.cols + grid.ref_c;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    if (cond.roll && i != ref_idx) roll[static_cast<size_t>(i)] = WrapPi(kTwoPi * u);
    if (!walkers || !present[static_cast<size_t>(i)]) continue;
    double x, y;
    grid.CellPosition(i % grid.cols, i / grid.cols, x, y);
    // A different instant per cell (people move between the database's shots); nobody stands
    // where the robot is.
    for (const sim::PersonState& p : walkers->At(4.0 * i))
      if (std::hypot(p.position.x - x, p.position.y - y) > 0.55)
        people[static_cast<size_t>(i)].push_back(p);
  }
  std::vector<Status> errors(static_cast<size_t>(std::max(1, threads)));
  auto work = [&](int worker) {
    sim::OmniRenderer renderer(world, calibration);
    auto vh = VisualHoming::Create(calibration, options);
    if (!vh.ok()) {
      errors[static_cast<size_t>(worker)] = vh.status();
      return;
    }
    cv::Mat raw, pano;
    for (int i = worker; i < n; i += threads) {
      if (!present[static_cast<size_t>(i)]) continue;
      double x, y;
      grid.CellPosition(i % grid.cols, i / grid.cols, x, y);
      CellView& cell = views.cells[static_cast<size_t>(i)];
      cell.roll_rad = roll[static_cast<size_t>(i)];
      sim::SceneState scene;
      scene.light = cond.light;
      scene.people = people[static_cast<size_t>(i)];
      scene.noise_seed = cond.seed * 100003u + static_cast<uint64_t>(i);
      if (Status s = renderer.Render({x, y, grid.heading_rad + cell.roll_rad}, scene, raw);
          !s.ok()) {
        errors[static_cast<size_t>(worker)] = s;
        return;
      }
      if (Status s = vh->Unwrap(raw, pano); !s.ok()) {
        errors[static_cast<size_t>(worker)] = s;
        return;
      }
      auto f = vh->Extract(pano);
      if (!f.ok()) {
        errors[static_cast<size_t>(worker)] = f.status();
        return;
      }
      cell.features = std::move(*f);
      cell.present = true;
      if (keep_panorama_of == kKeepAllPanoramas || i == keep_panorama_of)
        cell.panorama = pano.clone();
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < threads; ++w) pool.emplace_back(work, w);
  work(0);
  for (auto& t : pool) t.join();
  for (const Status& s : errors)
    if (!s.ok()) return s;
  for (int i = 0; i < n; ++i) views.skipped += !present[static_cast<size_t>(i)];
  views.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return views;
}

Result<GridViews> ReadDataset(const std::string& dir, const PanoramaGeometry& geometry_in,
                              const FeatureOptions& features, int& cols, int& rows) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Status::Invalid("dataset: " + dir + " is not a directory");
  const std::regex name(R"((\d+)_(\d+)\.pgm)");
  std::vector<std::tuple<int, int, fs::path>> files;
  cols = rows = 0;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string fname = e.path().filename().string();
    if (!std::regex_match(fname, m, name)) continue;
    // At most 3 digits before converting: std::stoi would throw on a 20-digit name.
    if (m[1].length() > 3 || m[2].length() > 3)
      return Status::Invalid("dataset: grid index too large in " + fname);
    const int x = std::stoi(m[1]), y = std::stoi(m[2]);
    if (x > 200 || y > 200) return Status::Invalid("dataset: grid index too large in " + fname);
    files.emplace_back(x, y, e.path());
    cols = std::max(cols, x + 1);
    rows = std::max(rows, y + 1);
  }
  if (files.empty()) return Status::Invalid("dataset: no <x>_<y>.pgm files in " + dir);
  auto fx = FeatureExtractor::Create(features);
  if (!fx.ok()) return fx.take_status();
  const auto t0 = std::chrono::steady_clock::now();
  GridViews views;
  views.cells.resize(static_cast<size_t>(cols) * static_cast<size_t>(rows));
  for (const auto& [x, y, path] : files) {
    cv::Mat img = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
    if (img.empty()) return Status::Invalid("dataset: cannot read " + path.string());
    PanoramaGeometry g = geometry_in;
    g.width_px = img.cols;
    g.height_px = img.rows;
    auto f = fx->Extract(img, g);
    if (!f.ok()) return Status::Invalid("dataset: " + path.string() + ": " + f.status().message());
    CellView& cell =
        views.cells[static_cast<size_t>(y) * static_cast<size_t>(cols) + static_cast<size_t>(x)];
    cell.present = true;
    cell.features = std::move(*f);
  }
  for (const CellView& c : views.cells) views.skipped += !c.present;
  views.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return views;
}

Status WriteDataset(const std::string& dir, const GridViews& views, int cols) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  for (size_t i = 0; i < views.cells.size(); ++i) {
    const CellView& c = views.cells[i];
    if (!c.present || c.panorama.empty()) continue;
    const std::string p = dir + "/" + std::to_string(i % static_cast<size_t>(cols)) + "_" +
                          std::to_string(i / static_cast<size_t>(cols)) + ".pgm";
    if (!cv::imwrite(p, c.panorama)) return Status::Invalid("dataset: cannot write " + p);
  }
  return Status::Ok();
}

FieldResult EvaluateReference(const VisualHoming& vh, const GridViews& current,
                              const FeatureSet& reference, int cols, int rows, int ref_c,
                              int ref_r) {
  const auto t0 = std::chrono::steady_clock::now();
  FieldResult out;
  out.field = HomeField(cols, rows);
  out.cells.resize(current.cells.size());
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const size_t i = static_cast<size_t>(r) * static_cast<size_t>(cols) + static_cast<size_t>(c);
      const CellView& view = current.cells[i];
      if (!view.present) continue;
      CellResult& cr = out.cells[i];
      cr.present = true;
      if (c == ref_c && r == ref_r) {
        out.field.Set(c, r, GridVector{0, 0});
        continue;
      }
      cr.obs = vh.Compare(view.features, reference);
      if (cr.obs.has_vector && cr.obs.home.norm() > 0) {
        // Robot frame -> grid axes: the robot's heading is the grid's plus the roll.
        const double a = cr.obs.home.direction_rad() + view.roll_rad;
        cr.vector = GridVector{std::cos(a), std::sin(a)};
      }
      out.field.Set(c, r, cr.vector);
    }
  }
  out.stats = EvaluateField(out.field, ref_c, ref_r);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace omninav::bench
