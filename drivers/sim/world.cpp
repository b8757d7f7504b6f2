#include "drivers/sim/world.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

namespace omninav::sim {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// Loading may use exceptions (start-up only); they are turned into a Status at the boundary.
struct LoadError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Longest side of a loaded photograph; larger ones are downsampled (INTER_AREA) on load since
// the renderers never resolve more detail than that on a picture of a metre or so.
constexpr int kMaxImageSidePx = 1024;

class Parser {
 public:
  Parser(std::string path) : path_(std::move(path)), file_(fs::path(path_).filename().string()) {}

  World Parse(const json& root) {
    World w;
    w.path = path_;
    Expect(root.is_object(), "", "expected a JSON object");
    CheckKeys(root, "",
              {"name", "wall_height", "floor", "ceiling", "texture_paths", "walls", "boxes",
               "lights", "people", "start", "route"});
    w.name = root.contains("name") ? String(root["name"], "name") : fs::path(path_).stem().string();
    w.wall_height_m =
        root.contains("wall_height") ? Positive(root["wall_height"], "wall_height") : 2.5;
    if (root.contains("texture_paths")) {
      const json& tp = root["texture_paths"];
      Expect(tp.is_array(), "texture_paths", "expected a list of directories");
      for (size_t i = 0; i < tp.size(); ++i) {
        fs::path d = String(tp[i], Index("texture_paths", i));
        if (d.is_relative()) d = fs::path(path_).parent_path() / d;
        dirs_.push_back(d);
      }
    }
    w.floor = SurfaceTexture(root, "floor", {"procedural", "tiles", 1, {170, 160, 145}});
    w.ceiling = SurfaceTexture(root, "ceiling", {"procedural", "plain", 0, {235, 235, 235}});

    if (root.contains("walls")) {
      const json& walls = root["walls"];
      Expect(walls.is_array(), "walls", "expected a list");
      for (size_t i = 0; i < walls.size(); ++i)
        w.walls.push_back(ParseWall(walls[i], Index("walls", i), w.wall_height_m));
    }
    if (root.contains("boxes")) {
      const json& boxes = root["boxes"];
      Expect(boxes.is_array(), "boxes", "expected a list");
      for (size_t i = 0; i < boxes.size(); ++i)
        w.boxes.push_back(ParseBox(boxes[i], Index("boxes", i)));
    }
    if (root.contains("lights")) {
      const json& lights = root["lights"];
      Expect(lights.is_object(), "lights", "expected an object of named lights");
      for (auto it = lights.begin(); it != lights.end(); ++it) {
        if (IsExtension(it.key())) continue;
        w.lights[it.key()] = ParseLight(it.value(), "lights." + it.key());
      }
      Expect(w.lights.count("day") > 0, "lights", "a \"day\" light is required");
    } else {
      w.lights["day"] = Light{};
    }
    if (root.contains("people")) w.people = ParsePeople(root["people"], "people");
    if (root.contains("start")) {
      const json& s = root["start"];
      Expect(
          s.is_array() && s.size() == 3 && s[0].is_number() && s[1].is_number() && s[2].is_number(),
          "start", "expected [x, y, heading]");
      w.start = {s[0].get<double>(), s[1].get<double>(), s[2].get<double>()};
    }
    if (root.contains("route")) {
      const json& r = root["route"];
      Expect(r.is_array(), "route", "expected a list of [x, y]");
      for (size_t i = 0; i < r.size(); ++i) w.route.push_back(Point(r[i], Index("route", i)));
    }
    // Geometry that cannot be driven: the start pose inside furniture or on a wall.
    Expect(w.Clearance({w.start.x_m, w.start.y_m}) > 1e-3, "start",
           "the start pose is inside a box or on a wall");
    for (size_t i = 0; i < w.route.size(); ++i)
      Expect(w.Clearance(w.route[i]) > 1e-3, Index("route", i),
             "route point is inside a box or on a wall");
    return w;
  }

 private:
  struct Default {
    const char* key;
    const char* kind;
    uint64_t seed;
    std::array<uint8_t, 3> rgb;
  };

  [[noreturn]] void Fail(const std::string& jpath, const std::string& msg) const {
    throw LoadError(file_ + ": " + (jpath.empty() ? std::string() : jpath + ": ") + msg);
  }
  void Expect(bool ok, const std::string& jpath, const std::string& msg) const {
    if (!ok) Fail(jpath, msg);
  }
  static bool IsExtension(const std::string& key) { return key.rfind("x-", 0) == 0; }
  static std::string Index(const std::string& p, size_t i) {
    return p + "[" + std::to_string(i) + "]";
  }
  static std::string Join(const std::string& p, const std::string& k) {
    return p.empty() ? k : p + "." + k;
  }

  void CheckKeys(const json& obj, const std::string& jpath,
                 std::initializer_list<const char*> allowed) const {
    Expect(obj.is_object(), jpath, "expected an object");
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      if (IsExtension(it.key())) continue;
      bool known = false;
      for (const char* a : allowed) known = known || it.key() == a;
      if (!known) Fail(Join(jpath, it.key()), "unknown key");
    }
  }
  double Number(const json& v, const std::string& jpath) const {
    Expect(v.is_number(), jpath, "expected a number");
    return v.get<double>();
  }
  double Positive(const json& v, const std::string& jpath) const {
    const double d = Number(v, jpath);
    Expect(d > 0, jpath, "must be positive");
    return d;
  }
  double NonNegative(const json& v, const std::string& jpath) const {
    const double d = Number(v, jpath);
    Expect(d >= 0, jpath, "must not be negative");
    return d;
  }
  std::string String(const json& v, const std::string& jpath) const {
    Expect(v.is_string(), jpath, "expected a string");
    return v.get<std::string>();
  }
  Vec2 Point(const json& v, const std::string& jpath) const {
    Expect(v.is_array() && v.size() == 2 && v[0].is_number() && v[1].is_number(), jpath,
           "expected [x, y]");
    return {v[0].get<double>(), v[1].get<double>()};
  }
  uint64_t Seed(const json& v, const std::string& jpath) const {
    Expect(v.is_number_integer() && v.get<int64_t>() >= 0, jpath,
           "expected a non-negative integer");
    return v.get<uint64_t>();
  }
  std::array<uint8_t, 3> Color(const json& v, const std::string& jpath) const {
    bool ok = v.is_array() && v.size() == 3;
    for (size_t i = 0; ok && i < 3; ++i)
      ok = v[i].is_number_integer() && v[i].get<int64_t>() >= 0 && v[i].get<int64_t>() <= 255;
    Expect(ok, jpath, "expected [r, g, b] with integers 0-255");
    return {v[0].get<uint8_t>(), v[1].get<uint8_t>(), v[2].get<uint8_t>()};
  }

  cv::Mat LoadImage(const std::string& name, const std::string& jpath) {
    std::vector<fs::path> candidates;
    if (fs::path(name).is_absolute()) {
      candidates.push_back(name);
    } else {
      candidates.push_back(fs::path(path_).parent_path() / name);
      for (const auto& d : dirs_) candidates.push_back(d / name);
    }
    for (const auto& c : candidates) {
      std::error_code ec;
      if (!fs::is_regular_file(c, ec)) continue;
      auto it = images_.find(c.string());
      if (it != images_.end()) return it->second;
      cv::Mat img = cv::imread(c.string(), cv::IMREAD_COLOR);
      Expect(!img.empty(), jpath, "cannot decode image \"" + c.string() + "\"");
      const int side = std::max(img.cols, img.rows);
      if (side > kMaxImageSidePx) {
        const double k = static_cast<double>(kMaxImageSidePx) / side;
        cv::resize(img, img, cv::Size(), k, k, cv::INTER_AREA);
      }
      images_[c.string()] = img;
      resolved_ = c.string();
      return img;
    }
    std::string where;
    for (const auto& c : candidates) where += (where.empty() ? "" : ", ") + c.string();
    Fail(jpath, "image \"" + name + "\" not found (looked in: " + where + ")");
  }

  // A texture object. `picture` means width_m/height_m/at place it; otherwise it tiles a surface.
  struct Spec {
    std::shared_ptr<const Texture> texture;
    std::string source;
    double width_m = 0, height_m = 0;
    Vec2 at;
  };
  Spec ParseTexture(const json& t, const std::string& jpath, bool picture) {
    CheckKeys(t, jpath,
              {"image", "procedural", "seed", "color", "tile_m", "width_m", "height_m", "at"});
    const bool has_image = t.contains("image"), has_proc = t.contains("procedural");
    Expect(has_image != has_proc, jpath, "expected exactly one of \"image\" or \"procedural\"");
    Spec s;
    if (picture) {
      for (const char* k : {"width_m", "height_m", "at"})
        Expect(t.contains(k), Join(jpath, k), "required for a picture hung on a wall");
      s.width_m = Positive(t["width_m"], Join(jpath, "width_m"));
      s.height_m = Positive(t["height_m"], Join(jpath, "height_m"));
      s.at = Point(t["at"], Join(jpath, "at"));
    } else {
      Expect(!t.contains("at"), Join(jpath, "at"), "only pictures hung on walls have a position");
      if (t.contains("width_m")) s.width_m = Positive(t["width_m"], Join(jpath, "width_m"));
      if (t.contains("height_m")) s.height_m = Positive(t["height_m"], Join(jpath, "height_m"));
    }
    if (has_image) {
      Expect(!t.contains("seed") && !t.contains("color") && !t.contains("tile_m"), jpath,
             "\"seed\", \"color\" and \"tile_m\" apply to procedural textures only");
      const std::string name = String(t["image"], Join(jpath, "image"));
      cv::Mat img = LoadImage(name, Join(jpath, "image"));
      s.source = resolved_;
      const double aspect = static_cast<double>(img.cols) / img.rows;
      if (!picture) {  // a tiled photograph: 1 m high unless told, width by aspect
        if (s.height_m == 0) s.height_m = s.width_m > 0 ? s.width_m / aspect : 1.0;
        if (s.width_m == 0) s.width_m = s.height_m * aspect;
      }
      s.texture = std::make_shared<Texture>(img.clone(), s.width_m, s.height_m, /*wrap=*/!picture);
      return s;
    }
    ProceduralSpec p;
    const std::string kind = String(t["procedural"], Join(jpath, "procedural"));
    Expect(
        ParseProceduralKind(kind, &p.kind), Join(jpath, "procedural"),
        "unknown procedural texture \"" + kind + "\" (plain, noise, stripes, tiles, wood, bricks)");
    if (t.contains("seed")) p.seed = Seed(t["seed"], Join(jpath, "seed"));
    if (t.contains("color")) p.rgb = Color(t["color"], Join(jpath, "color"));
    if (t.contains("tile_m")) p.tile_m = Positive(t["tile_m"], Join(jpath, "tile_m"));
    if (picture) p.tile_m = std::max(s.width_m, s.height_m);
    s.texture = std::make_shared<Texture>(Texture::Procedural(p));
    s.source = std::string("procedural:") + kind;
    return s;
  }

  std::shared_ptr<const Texture> SurfaceTexture(const json& root, const char* key, Default d) {
    if (root.contains(key)) {
      const json& o = root[key];
      CheckKeys(o, key, {"texture"});
      Expect(o.contains("texture"), key, "expected {\"texture\": {...}}");
      return ParseTexture(o["texture"], Join(key, "texture"), false).texture;
    }
    ProceduralSpec p;
    ParseProceduralKind(d.kind, &p.kind);
    p.seed = d.seed;
    p.rgb = d.rgb;
    return std::make_shared<Texture>(Texture::Procedural(p));
  }

  Picture ToPicture(const Spec& s, const Wall& w, const std::string& jpath) const {
    Picture p{s.at.x, s.at.y, s.width_m, s.height_m, s.texture, s.source};
    constexpr double kEps = 1e-6;
    Expect(
        p.u0_m >= -kEps && p.u0_m + p.width_m <= w.length_m() + kEps, Join(jpath, "at"),
        "the picture does not fit along the wall (length " + std::to_string(w.length_m()) + " m)");
    Expect(p.z0_m >= -kEps && p.z0_m + p.height_m <= w.height_m + kEps, Join(jpath, "at"),
           "the picture does not fit in the wall's height");
    return p;
  }

  Wall ParseWall(const json& o, const std::string& jpath, double wall_height) {
    CheckKeys(o, jpath, {"from", "to", "height", "base", "texture", "textures"});
    Expect(o.contains("from"), Join(jpath, "from"), "required");
    Expect(o.contains("to"), Join(jpath, "to"), "required");
    Wall w;
    w.from = Point(o["from"], Join(jpath, "from"));
    w.to = Point(o["to"], Join(jpath, "to"));
    Expect(w.length_m() > 1e-6, jpath, "zero-length wall");
    w.height_m = o.contains("height") ? Positive(o["height"], Join(jpath, "height")) : wall_height;
    if (o.contains("base")) {
      w.base = ParseTexture(o["base"], Join(jpath, "base"), false).texture;
    } else {
      if (!default_base_) {
        ProceduralSpec p;
        p.rgb = {205, 205, 200};
        default_base_ = std::make_shared<Texture>(Texture::Procedural(p));
      }
      w.base = default_base_;
    }
    Expect(!(o.contains("texture") && o.contains("textures")), jpath,
           "use either \"texture\" or \"textures\", not both");
    if (o.contains("texture"))
      w.pictures.push_back(ToPicture(ParseTexture(o["texture"], Join(jpath, "texture"), true), w,
                                     Join(jpath, "texture")));
    if (o.contains("textures")) {
      const json& ts = o["textures"];
      Expect(ts.is_array(), Join(jpath, "textures"), "expected a list of pictures");
      for (size_t i = 0; i < ts.size(); ++i) {
        const std::string p = Index(Join(jpath, "textures"), i);
        w.pictures.push_back(ToPicture(ParseTexture(ts[i], p, true), w, p));
      }
    }
    return w;
  }

  Box ParseBox(const json& o, const std::string& jpath) {
    CheckKeys(o, jpath, {"center", "size", "height", "yaw", "texture"});
    for (const char* k : {"center", "size", "height"})
      Expect(o.contains(k), Join(jpath, k), "required");
    Box b;
    b.shape.center = Point(o["center"], Join(jpath, "center"));
    const Vec2 size = Point(o["size"], Join(jpath, "size"));
    Expect(size.x > 0 && size.y > 0, Join(jpath, "size"), "sizes must be positive");
    b.shape.half_x = size.x / 2;
    b.shape.half_y = size.y / 2;
    b.height_m = Positive(o["height"], Join(jpath, "height"));
    b.shape.yaw_rad = o.contains("yaw") ? Number(o["yaw"], Join(jpath, "yaw")) : 0.0;
    if (o.contains("texture")) {
      b.texture = ParseTexture(o["texture"], Join(jpath, "texture"), false).texture;
    } else {
      ProceduralSpec p;
      p.kind = ProceduralKind::kWood;
      p.rgb = {150, 110, 70};
      b.texture = std::make_shared<Texture>(Texture::Procedural(p));
    }
    return b;
  }

  Light ParseLight(const json& o, const std::string& jpath) const {
    CheckKeys(o, jpath, {"gain", "tint", "lamps"});
    Light l;
    if (o.contains("gain")) l.gain = NonNegative(o["gain"], Join(jpath, "gain"));
    if (o.contains("tint")) {
      const json& t = o["tint"];
      Expect(
          t.is_array() && t.size() == 3 && t[0].is_number() && t[1].is_number() && t[2].is_number(),
          Join(jpath, "tint"), "expected [r, g, b] factors");
      for (size_t i = 0; i < 3; ++i) {
        l.tint_rgb[i] = t[i].get<double>();
        Expect(l.tint_rgb[i] >= 0, Join(jpath, "tint"), "factors must not be negative");
      }
    }
    if (o.contains("lamps")) {
      const json& ls = o["lamps"];
      Expect(ls.is_array(), Join(jpath, "lamps"), "expected a list");
      for (size_t i = 0; i < ls.size(); ++i) {
        const std::string p = Index(Join(jpath, "lamps"), i);
        CheckKeys(ls[i], p, {"at", "radius", "gain"});
        Expect(ls[i].contains("at"), Join(p, "at"), "required");
        Expect(ls[i].contains("radius"), Join(p, "radius"), "required");
        Lamp lamp;
        lamp.at = Point(ls[i]["at"], Join(p, "at"));
        lamp.radius_m = Positive(ls[i]["radius"], Join(p, "radius"));
        lamp.gain = ls[i].contains("gain") ? NonNegative(ls[i]["gain"], Join(p, "gain")) : 1.0;
        l.lamps.push_back(lamp);
      }
    }
    return l;
  }

  PeopleSpec ParsePeople(const json& o, const std::string& jpath) const {
    CheckKeys(o, jpath, {"count", "radius", "height", "speed_mps", "seed"});
    PeopleSpec p;
    if (o.contains("count")) {
      Expect(o["count"].is_number_integer() && o["count"].get<int64_t>() >= 0 &&
                 o["count"].get<int64_t>() <= 1000,
             Join(jpath, "count"), "expected an integer 0-1000");
      p.count = o["count"].get<int>();
    }
    if (o.contains("radius")) p.radius_m = Positive(o["radius"], Join(jpath, "radius"));
    if (o.contains("height")) p.height_m = Positive(o["height"], Join(jpath, "height"));
    if (o.contains("speed_mps")) p.speed_mps = Positive(o["speed_mps"], Join(jpath, "speed_mps"));
    if (o.contains("seed")) p.seed = Seed(o["seed"], Join(jpath, "seed"));
    return p;
  }

  std::string path_, file_;
  std::vector<fs::path> dirs_;
  std::map<std::string, cv::Mat> images_;
  std::string resolved_;
  std::shared_ptr<const Texture> default_base_;
};

}  // namespace

double Light::IlluminationAt(Vec2 p) const {
  double k = 1.0;
  for (const auto& l : lamps) {
    const Vec2 d = p - l.at;
    const double s2 = Dot(d, d) / (l.radius_m * l.radius_m);
    if (s2 < 1) k += l.gain * (1 - s2) * (1 - s2);
  }
  return gain * k;
}

Vec2 World::min_corner() const {
  Vec2 m{std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
  auto take = [&](Vec2 p) { m = {std::min(m.x, p.x), std::min(m.y, p.y)}; };
  for (const auto& w : walls) take(w.from), take(w.to);
  for (const auto& b : boxes) {
    Vec2 c[4];
    b.shape.Corners(c);
    for (auto& p : c) take(p);
  }
  return walls.empty() && boxes.empty() ? Vec2{} : m;
}

Vec2 World::max_corner() const {
  Vec2 m{std::numeric_limits<double>::lowest(), std::numeric_limits<double>::lowest()};
  auto take = [&](Vec2 p) { m = {std::max(m.x, p.x), std::max(m.y, p.y)}; };
  for (const auto& w : walls) take(w.from), take(w.to);
  for (const auto& b : boxes) {
    Vec2 c[4];
    b.shape.Corners(c);
    for (auto& p : c) take(p);
  }
  return walls.empty() && boxes.empty() ? Vec2{} : m;
}

double World::Clearance(Vec2 p) const {
  double d = std::numeric_limits<double>::max();
  for (const auto& w : walls) d = std::min(d, PointSegmentDistance(p, w.from, w.to));
  for (const auto& b : boxes) d = std::min(d, PointBoxDistance(p, b.shape));
  return d;
}

bool World::SegmentClear(Vec2 a, Vec2 b, double radius) const {
  for (const auto& w : walls)
    if (SegmentSegmentDistance(a, b, w.from, w.to) < radius) return false;
  for (const auto& bx : boxes) {
    Vec2 c[4];
    bx.shape.Corners(c);
    if (PointBoxDistance(a, bx.shape) < radius || PointBoxDistance(b, bx.shape) < radius)
      return false;
    for (int i = 0; i < 4; ++i)
      if (SegmentSegmentDistance(a, b, c[i], c[(i + 1) % 4]) < radius) return false;
  }
  return true;
}

std::optional<double> World::CastRay2D(Vec2 origin, double angle_rad) const {
  const Vec2 dir{std::cos(angle_rad), std::sin(angle_rad)};
  std::optional<double> best;
  for (const auto& w : walls)
    if (auto h = RaySegment(origin, dir, w.from, w.to); h && (!best || h->t < *best)) best = h->t;
  for (const auto& b : boxes)
    if (auto h = RayBox(origin, dir, b.shape); h) {
      const double t = std::max(h->t_in, 0.0);
      if (!best || t < *best) best = t;
    }
  return best;
}

Result<World> ParseWorld(const std::string& json_text, const std::string& path) {
  const std::string file = fs::path(path).filename().string();
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::parse_error& e) {
    return Status::Invalid(file + ": JSON syntax error at byte " + std::to_string(e.byte) + ": " +
                           e.what());
  } catch (const json::exception& e) {  // e.g. a number too large for a double (out_of_range 406)
    return Status::Invalid(file + ": JSON value out of range: " + e.what());
  }
  try {
    return Parser(path).Parse(root);
  } catch (const LoadError& e) {
    return Status::Invalid(e.what());
  } catch (const std::exception& e) {  // e.g. json type errors we did not anticipate
    return Status::Invalid(file + ": " + e.what());
  }
}

Result<World> LoadWorld(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::FromErrno(errno ? errno : ENOENT, "cannot open world file " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseWorld(ss.str(), path);
}

}  // namespace omninav::sim
