#include "drivers/sim/scene.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace omninav::sim {
namespace {

constexpr double kPersonTexelsPerM = 160.0;
constexpr int kPersonLooks = 8;

// Clothing for person look `id`: trousers, a patterned shirt, skin and hair, wrapped around the
// cylinder (u = angle * radius). Deterministic in id.
std::shared_ptr<const Texture> MakePerson(int id, double radius, double height) {
  const int w = std::max(16, static_cast<int>(2 * kPi * radius * kPersonTexelsPerM));
  const int h = std::max(16, static_cast<int>(height * kPersonTexelsPerM));
  static const std::array<uint8_t, 3> kShirts[kPersonLooks] = {
      {200, 40, 40},   {40, 90, 190},  {230, 200, 60}, {60, 160, 80},
      {240, 240, 240}, {150, 60, 160}, {240, 130, 40}, {90, 90, 90}};
  static const std::array<uint8_t, 3> kTrousers[kPersonLooks] = {
      {40, 45, 70}, {60, 50, 40}, {30, 30, 30}, {110, 100, 80},
      {50, 60, 90}, {70, 70, 70}, {35, 40, 60}, {120, 90, 60}};
  const int look = id % kPersonLooks;
  ProceduralSpec shirt;
  shirt.kind = (look % 2 == 0) ? ProceduralKind::kStripes : ProceduralKind::kNoise;
  shirt.seed = static_cast<uint64_t>(100 + id);
  shirt.rgb = kShirts[look];
  shirt.tile_m = 1.0;
  shirt.pixels_per_m = kPersonTexelsPerM;
  ProceduralSpec trousers = shirt;
  trousers.kind = ProceduralKind::kNoise;
  trousers.rgb = kTrousers[look];
  const Texture ts = Texture::Procedural(shirt), tt = Texture::Procedural(trousers);
  cv::Mat img(h, w, CV_8UC3);
  const int legs = static_cast<int>(0.47 * h), torso = static_cast<int>(0.82 * h);
  const int neck = static_cast<int>(0.86 * h);
  // Rows count from the top of the image (head) down.
  cv::Mat shirt_img, trousers_img;
  cv::resize(ts.level(0), shirt_img, cv::Size(w, torso - legs));
  cv::resize(tt.level(0), trousers_img, cv::Size(w, legs));
  trousers_img.copyTo(img.rowRange(h - legs, h));
  shirt_img.copyTo(img.rowRange(h - torso, h - legs));
  img.rowRange(h - neck, h - torso).setTo(cv::Scalar(120, 150, 200));
  img.rowRange(0, h - neck).setTo(cv::Scalar(110, 140, 190));  // face
  // Hair on the back half of the head (u beyond half the circumference) and a dark belt.
  img(cv::Rect(w / 2, 0, w - w / 2, h - neck)).setTo(cv::Scalar(30, 40, 60));
  img.rowRange(h - legs - 3, h - legs).setTo(cv::Scalar(20, 20, 20));
  return std::make_shared<Texture>(img, 2 * kPi * radius, height, /*wrap=*/true);
}

}  // namespace

LightField::LightField(const World& world, const Light& light) {
  value_ = static_cast<float>(light.gain);
  flat_ = light.lamps.empty();
  if (flat_) return;
  constexpr double kCellM = 0.1;
  const Vec2 lo = world.min_corner() - Vec2{0.5, 0.5}, hi = world.max_corner() + Vec2{0.5, 0.5};
  x0_ = lo.x;
  y0_ = lo.y;
  inv_cell_ = 1.0 / kCellM;
  nx_ = static_cast<int>(std::ceil((hi.x - lo.x) / kCellM)) + 2;
  const int ny = static_cast<int>(std::ceil((hi.y - lo.y) / kCellM)) + 2;
  max_x_ = static_cast<float>(nx_ - 2);
  max_y_ = static_cast<float>(ny - 2);
  grid_.resize(static_cast<size_t>(nx_) * static_cast<size_t>(ny));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx_; ++i)
      grid_[static_cast<size_t>(j) * static_cast<size_t>(nx_) + static_cast<size_t>(i)] =
          static_cast<float>(light.IlluminationAt({x0_ + i * kCellM, y0_ + j * kCellM}));
}

SceneCaster::SceneCaster(const World& world) : world_(world) {
  for (const Box& b : world.boxes) {
    box_cos_.push_back(std::cos(b.shape.yaw_rad));
    box_sin_.push_back(std::sin(b.shape.yaw_rad));
  }
  for (int i = 0; i < kPersonLooks; ++i)
    person_textures_.push_back(MakePerson(i, world.people.radius_m, world.people.height_m));
}

const LightField& SceneCaster::Field(const std::string& name, const Light& light) {
  auto it = fields_.find(name);
  if (it == fields_.end()) it = fields_.emplace(name, LightField(world_, light)).first;
  return it->second;
}

void SceneCaster::SetPeople(const std::vector<PersonState>& people) {
  people_ = people;
}

void SceneCaster::Cast(Vec2 origin, Vec2 dir, const LightField& field, ColumnHits& out) const {
  out.n = 0;
  const float ceiling = static_cast<float>(world_.wall_height_m);
  double limit = 1e30;  // distance of the nearest hit reaching the ceiling
  Hit buf[64];
  int n = 0;
  auto push = [&](const Hit& h) {
    if (n < 64) buf[n++] = h;
    if (h.top_m >= ceiling - 1e-4f) limit = std::min(limit, static_cast<double>(h.t_in));
  };
  for (size_t i = 0; i < world_.walls.size(); ++i) {
    const Wall& w = world_.walls[i];
    const auto s = RaySegment(origin, dir, w.from, w.to);
    if (!s || s->t >= limit) continue;
    const Vec2 e = w.to - w.from;
    const double len = Norm(e);
    Hit h;
    h.t_in = h.t_out = static_cast<float>(s->t);
    h.top_m = static_cast<float>(w.height_m);
    h.u_m = static_cast<float>(s->s * len);
    h.cos_incidence = static_cast<float>(std::abs(Cross(dir, e)) / len);
    h.object = static_cast<uint16_t>(i);
    h.kind = SurfaceKind::kWall;
    // Which pictures span this column's u is decided once per column, not once per pixel.
    for (size_t k = 0; k < w.pictures.size() && k < 32; ++k) {
      const float du = h.u_m - static_cast<float>(w.pictures[k].u0_m);
      if (du >= 0 && du < static_cast<float>(w.pictures[k].width_m))
        h.picture_mask |= uint32_t{1} << k;
    }
    push(h);
  }
  for (size_t i = 0; i < world_.boxes.size(); ++i) {
    const Box& b = world_.boxes[i];
    const double c = box_cos_[i], sn = box_sin_[i];
    const auto iv = RayBox(origin, dir, b.shape, c, sn);
    if (!iv) continue;
    const double t_in = std::max(iv->t_in, 0.0);
    if (t_in >= limit) continue;
    const Vec2 e = origin + dir * t_in - b.shape.center;
    const Vec2 l{c * e.x + sn * e.y, -sn * e.x + c * e.y};
    const double hx = b.shape.half_x, hy = b.shape.half_y;
    const Vec2 dl{c * dir.x + sn * dir.y, -sn * dir.x + c * dir.y};
    double u, cosi;
    if (std::abs(std::abs(l.x) - hx) < std::abs(std::abs(l.y) - hy)) {
      u = l.x > 0 ? l.y + hy : 2 * hy + 2 * hx + (hy - l.y);
      cosi = std::abs(dl.x);
    } else {
      u = l.y > 0 ? 2 * hy + (hx - l.x) : 4 * hy + 2 * hx + (l.x + hx);
      cosi = std::abs(dl.y);
    }
    Hit h;
    h.t_in = static_cast<float>(t_in);
    h.t_out = static_cast<float>(iv->t_out);
    h.top_m = static_cast<float>(b.height_m);
    h.u_m = static_cast<float>(u);
    h.cos_incidence = static_cast<float>(cosi);
    h.object = static_cast<uint16_t>(i);
    h.kind = SurfaceKind::kBox;
    push(h);
  }
  const double r = world_.people.radius_m;
  for (size_t i = 0; i < people_.size(); ++i) {
    const auto iv = RayCircle(origin, dir, people_[i].position, r);
    if (!iv) continue;
    const double t_in = std::max(iv->t_in, 0.0);
    if (t_in >= limit) continue;
    const Vec2 d = origin + dir * t_in - people_[i].position;
    Hit h;
    h.t_in = static_cast<float>(t_in);
    h.t_out = static_cast<float>(iv->t_out);
    h.top_m = static_cast<float>(world_.people.height_m);
    h.u_m = static_cast<float>((std::atan2(d.y, d.x) + kPi) * r);
    h.cos_incidence = static_cast<float>(std::abs(Dot(dir, d)) / r);
    h.object = static_cast<uint16_t>(i);
    h.kind = SurfaceKind::kPerson;
    push(h);
  }
  std::sort(buf, buf + n, [](const Hit& a, const Hit& b) { return a.t_in < b.t_in; });
  for (int i = 0; i < n && out.n < kMaxHits; ++i) {
    if (static_cast<double>(buf[i].t_in) > limit) break;
    Hit& h = out.hits[out.n++];
    h = buf[i];
    const float cosi = h.cos_incidence > 0.2f ? h.cos_incidence : 0.2f;
    h.light = field.At(origin + dir * static_cast<double>(h.t_in)) * (0.7f + 0.3f * cosi);
    if (buf[i].top_m >= ceiling - 1e-4f) break;
  }
}

const uint8_t* SceneCaster::ShadeSide(const Hit& h, float z_m, float log2_footprint_m) const {
  switch (h.kind) {
    case SurfaceKind::kWall: {
      const Wall& w = world_.walls[h.object];
      for (uint32_t m = h.picture_mask; m != 0; m &= m - 1) {
        const Picture& p = w.pictures[static_cast<size_t>(__builtin_ctz(m))];
        const float dz = z_m - static_cast<float>(p.z0_m);
        if (dz >= 0 && dz < static_cast<float>(p.height_m))
          return p.texture->Sample(h.u_m - static_cast<float>(p.u0_m), dz,
                                   p.texture->LevelFor(log2_footprint_m));
      }
      for (size_t k = 32; k < w.pictures.size(); ++k) {  // rare: walls with over 32 pictures
        const Picture& p = w.pictures[k];
        const float du = h.u_m - static_cast<float>(p.u0_m), dz = z_m - static_cast<float>(p.z0_m);
        if (du >= 0 && dz >= 0 && du < static_cast<float>(p.width_m) &&
            dz < static_cast<float>(p.height_m))
          return p.texture->Sample(du, dz, p.texture->LevelFor(log2_footprint_m));
      }
      return w.base->Sample(h.u_m, z_m, w.base->LevelFor(log2_footprint_m));
    }
    case SurfaceKind::kBox: {
      const Texture& t = *world_.boxes[h.object].texture;
      return t.Sample(h.u_m, z_m, t.LevelFor(log2_footprint_m));
    }
    case SurfaceKind::kPerson: {
      const int id = people_[h.object].id;
      const Texture& t = *person_textures_[static_cast<size_t>(std::abs(id) % kPersonLooks)];
      return t.Sample(h.u_m, z_m, t.LevelFor(log2_footprint_m));
    }
  }
  return nullptr;
}

const uint8_t* SceneCaster::ShadeTop(const Hit& h, Vec2 p, float log2_footprint_m) const {
  if (h.kind == SurfaceKind::kBox) {
    const Texture& t = *world_.boxes[h.object].texture;
    return t.Sample(p.x, p.y, t.LevelFor(log2_footprint_m));
  }
  static const uint8_t kHair[3] = {30, 40, 60};
  return kHair;
}

}  // namespace omninav::sim
