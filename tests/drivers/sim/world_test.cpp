#include "drivers/sim/world.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/drivers/sim/test_util.h"

namespace omninav::sim {
namespace {

using testing::WorldPath;
using testing::WriteTemp;

// A minimal valid world with one placeholder the tests replace.
std::string World(const std::string& walls, const std::string& extra = "") {
  return R"({"name": "t", "texture_paths": ["/usr/share/doc/opencv-doc/examples/data"],
             "walls": [)" +
         walls + "]" + extra + R"(, "start": [1.0, 1.0, 0.0]})";
}
const char* kSquare =
    R"({"from": [0, 0], "to": [4, 0]}, {"from": [4, 0], "to": [4, 4]},
       {"from": [4, 4], "to": [0, 4]}, {"from": [0, 4], "to": [0, 0]})";

std::string LoadError(const std::string& file, const std::string& text) {
  auto w = LoadWorld(WriteTemp(file, text));
  return w.ok() ? std::string("(loaded)") : w.status().message();
}

TEST(WorldTest, LoadsEveryShippedWorld) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(WorldPath(""))) {
    if (entry.path().extension() != ".json") continue;
    ++n;
    const std::string name = entry.path().filename().string();
    auto w = LoadWorld(entry.path().string());
    ASSERT_TRUE(w.ok()) << name << ": " << w.status().message();
    EXPECT_FALSE(w->walls.empty());
    EXPECT_TRUE(w->lights.count("day"));
    EXPECT_TRUE(w->lights.count("night"));
    EXPECT_GT(w->Clearance({w->start.x_m, w->start.y_m}), 0.25) << name;
    for (const auto& p : w->route) EXPECT_GT(w->Clearance(p), 0.25) << name;
    // The teaching route is drivable by a robot of radius 0.25 m with a little margin.
    for (size_t i = 0; i + 1 < w->route.size(); ++i)
      EXPECT_TRUE(w->SegmentClear(w->route[i], w->route[i + 1], 0.28))
          << name << ": route leg " << i << " -> " << i + 1;
  }
  EXPECT_GE(n, 1);
}

TEST(WorldTest, SmallWorldContents) {
  auto w = LoadWorld(WorldPath("small.json"));
  ASSERT_TRUE(w.ok()) << w.status().message();
  EXPECT_EQ(w->name, "small-two-rooms");
  EXPECT_DOUBLE_EQ(w->wall_height_m, 2.5);
  EXPECT_EQ(w->boxes.size(), 2u);
  ASSERT_EQ(w->walls[2].pictures.size(), 2u);  // "textures": [two pictures]
  EXPECT_DOUBLE_EQ(w->walls[0].pictures[0].u0_m, 1.0);
  EXPECT_NE(w->walls[0].pictures[0].source.find("graf1.png"), std::string::npos);
  EXPECT_EQ(w->lights.at("night").lamps.size(), 1u);
  EXPECT_EQ(w->people.count, 2);
  EXPECT_EQ(w->route.size(), 6u);
}

TEST(WorldTest, DefaultsAndExtensionKeys) {
  auto w = ParseWorld(World(kSquare, R"(, "x-anything": {"whatever": 1})"), "/tmp/d.json");
  ASSERT_TRUE(w.ok()) << w.status().message();
  EXPECT_DOUBLE_EQ(w->walls[0].height_m, 2.5);
  EXPECT_TRUE(w->lights.count("day"));
  EXPECT_EQ(w->people.count, 0);
  ASSERT_TRUE(w->floor && w->ceiling && w->walls[0].base);
}

TEST(WorldTest, BadFilesNameFileAndPath) {
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {World(R"({"from": [0, 0], "to": [4]})"), "office.json: walls[0].to: expected [x, y]"},
      {World(std::string(kSquare) + R"(, {"from": [1, 1], "to": [2, 1], "colour": 3})"),
       "office.json: walls[4].colour: unknown key"},
      {World(std::string(kSquare) + R"(, {"from": [1, 1], "to": [1, 1]})"),
       "office.json: walls[4]: zero-length wall"},
      {World(kSquare, R"(, "wall_height": "high")"), "office.json: wall_height: expected a number"},
      // A number too large for a double (found by fuzz_world): an error, not an abort.
      {World(kSquare, R"(, "wall_height": 17e0000000000000006323172129685518562)"),
       "office.json: JSON value out of range"},
      {World(kSquare, R"(, "boxes": [{"center": [2, 2], "size": [1, -1], "height": 1}])"),
       "office.json: boxes[0].size: sizes must be positive"},
      {World(kSquare, R"(, "boxes": [{"center": [2, 2], "size": [1, 1], "height": 0}])"),
       "office.json: boxes[0].height: must be positive"},
      {World(std::string(kSquare) +
             R"(, {"from": [1, 1], "to": [2, 1], "texture": {"image": "no_such_photo.png",
                   "width_m": 0.5, "height_m": 0.5, "at": [0, 1]}})"),
       "office.json: walls[4].texture.image: image \"no_such_photo.png\" not found"},
      {World(std::string(kSquare) +
             R"(, {"from": [1, 1], "to": [2, 1], "texture": {"image": "graf1.png",
                   "width_m": 1.5, "height_m": 0.5, "at": [0, 1]}})"),
       "office.json: walls[4].texture.at: the picture does not fit along the wall"},
      {World(std::string(kSquare) +
             R"(, {"from": [1, 1], "to": [2, 1], "base": {"procedural": "marble"}})"),
       "office.json: walls[4].base.procedural: unknown procedural texture \"marble\""},
      {World(kSquare, R"(, "lights": {"night": {"gain": 0.3}})"),
       "office.json: lights: a \"day\" light is required"},
      {World(kSquare, R"(, "lights": {"day": {"lamps": [{"at": [1, 1], "radius": 0}]}})"),
       "office.json: lights.day.lamps[0].radius: must be positive"},
      {World(kSquare, R"(, "people": {"count": 2.5})"),
       "office.json: people.count: expected an integer 0-1000"},
      {World(kSquare, R"(, "floor": {"texture": {"procedural": "tiles", "color": [300, 0, 0]}})"),
       "office.json: floor.texture.color: expected [r, g, b] with integers 0-255"},
      {World(kSquare, R"(, "boxes": [{"center": [1, 1], "size": [1, 1], "height": 1}])"),
       "office.json: start: the start pose is inside a box or on a wall"},
      {R"({"walls": [)", "office.json: JSON syntax error"},
      {R"([1, 2])", "office.json: expected a JSON object"},
  };
  for (const auto& c : cases) {
    const std::string msg = LoadError("office.json", c.text);
    EXPECT_EQ(msg.rfind(c.expect, 0), 0u) << "got:      " << msg << "\nexpected: " << c.expect;
  }
}

TEST(WorldTest, MissingFileIsAnError) {
  auto w = LoadWorld("/nonexistent/world.json");
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.status().message().find("/nonexistent/world.json"), std::string::npos);
}

TEST(WorldTest, LightsAndLamps) {
  auto w = LoadWorld(WorldPath("small.json"));
  ASSERT_TRUE(w.ok());
  const Light& night = w->lights.at("night");
  const Lamp& lamp = night.lamps[0];
  EXPECT_NEAR(night.IlluminationAt(lamp.at), night.gain * (1 + lamp.gain), 1e-12);
  EXPECT_NEAR(night.IlluminationAt(lamp.at + Vec2{lamp.radius_m + 0.01, 0}), night.gain, 1e-12);
  EXPECT_DOUBLE_EQ(w->lights.at("day").IlluminationAt({0, 0}), 1.0);
}

}  // namespace
}  // namespace omninav::sim
