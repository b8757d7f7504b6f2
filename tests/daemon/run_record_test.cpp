// RunRecord (daemon/bench/run_record.h): JSON round trip, strict parsing with the failing path
// named, and the pictures drawn from a record on a real world file.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>

#include "daemon/bench/roam_plots.h"
#include "daemon/bench/run_record.h"
#include "drivers/sim/world.h"

namespace omninav::roam {
namespace {

RunRecord Sample() {
  RunRecord r;
  r.world = "etc/worlds/small.json";
  r.sim_seconds = 42.5;
  r.nodes = {{1, "start", 1.0, 1.0, false}, {2, "p1", 2.5, 1.2, true}};
  r.edges = {{1, 2}, {2, 1}};
  r.trajectory = {{0.0, 1.0, 1.0, -1}, {5.0, 2.5, 1.2, -1}, {6.0, 2.4, 1.2, 0}, {9.0, 1.0, 1.0, 0}};
  r.phases = {{0.0, "READY"}, {1.0, "MAPPING"}, {6.0, "NAVIGATING/ALIGNMENT"}};
  r.targets = {{0, 1, true, 3.2, 1.1, 6.0, 9.0, "day", "reached", 0}};
  return r;
}

TEST(RunRecord, RoundTrips) {
  auto back = ParseRunRecord(FormatRunRecord(Sample()), "mem");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->world, "etc/worlds/small.json");
  ASSERT_EQ(back->nodes.size(), 2u);
  EXPECT_TRUE(back->nodes[1].poor);
  EXPECT_EQ(back->node(2)->name, "p1");
  ASSERT_EQ(back->trajectory.size(), 4u);
  EXPECT_EQ(back->trajectory[2].target, 0);
  EXPECT_DOUBLE_EQ(back->targets[0].error_cm, 3.2);
  EXPECT_EQ(back->phases[2].phase, "NAVIGATING/ALIGNMENT");
}

std::string Error(const std::string& text) {
  auto r = ParseRunRecord(text, "run.json");
  return r.ok() ? "" : r.status().message();
}

TEST(RunRecord, BadInputNamesThePath) {
  const std::string base = FormatRunRecord(Sample());
  EXPECT_NE(Error("{").find("run.json: not valid JSON"), std::string::npos);
  EXPECT_NE(Error("[]").find("not an object"), std::string::npos);
  nlohmann::json j = nlohmann::json::parse(base);
  auto with = [&](auto edit) {
    nlohmann::json k = j;
    edit(k);
    return Error(k.dump());
  };
  EXPECT_EQ(with([](nlohmann::json&) {}), "");
  EXPECT_NE(with([](nlohmann::json& k) { k["extra"] = 1; }).find("extra: unknown key"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& k) { k.erase("sim_seconds"); }).find("sim_seconds: missing"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& k) {
              k["targets"][0]["error_cm"] = "3";
            }).find("targets[0].error_cm: not a finite number"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& k) { k["nodes"][1]["id"] = -4; }).find("nodes[1].id"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& k) { k["edges"][0] = {1}; }).find("edges[0]"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& k) {
              k["trajectory"][1] = {1, 2, 3};
            }).find("trajectory[1]"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& k) { k["trajectory"][3][3] = 5; }).find("no such target"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& k) {
              k["phases"][0] = {0, 3};
            }).find("phases[0][1]"),
            std::string::npos);
  EXPECT_NE(LoadRunRecord("/nonexistent/run.json").status().message().find("cannot open"),
            std::string::npos);
}

TEST(RunRecord, DrawsThePictures) {
  auto world = sim::LoadWorld(
      std::string(std::getenv("OMNINAV_SOURCE_DIR") ? std::getenv("OMNINAV_SOURCE_DIR") : ".") +
      "/etc/worlds/small.json");
  ASSERT_TRUE(world.ok()) << world.status().message();
  const std::string dir = ::testing::TempDir() + "/run_record_plots";
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(WritePlots(Sample(), *world, dir).ok());
  for (const char* name : {"roam_map.png", "roam_phases.png", "roam_errors.png"}) {
    const cv::Mat img = cv::imread(dir + "/" + name);
    EXPECT_FALSE(img.empty()) << name;
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/roam_targets.csv"));
}

}  // namespace
}  // namespace omninav::roam
