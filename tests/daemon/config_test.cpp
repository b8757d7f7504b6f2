#include "daemon/config/config.h"
#include "daemon/runtime/daemon.h"

#include <dirent.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

namespace omninav {
namespace {

using ::testing::HasSubstr;

std::string SourceDir() {
  const char* d = std::getenv("OMNINAV_SOURCE_DIR");
  return d ? d : OMNINAV_TEST_SOURCE_DIR;
}

std::vector<std::string> ShippedConfigs() {
  std::vector<std::string> out;
  const std::string dir = SourceDir() + "/etc";
  DIR* d = ::opendir(dir.c_str());
  if (!d) return out;
  while (dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.size() > 5 && name.substr(name.size() - 5) == ".toml") out.push_back(dir + "/" + name);
  }
  ::closedir(d);
  return out;
}

TEST(ConfigTest, EveryShippedConfigLoads) {
  const auto files = ShippedConfigs();
  ASSERT_GE(files.size(), 2u) << "expected etc/omninav.toml and etc/omninav-sim.toml";
  for (const auto& f : files) {
    auto c = LoadConfig(f);
    EXPECT_TRUE(c.ok()) << f << ": " << c.status().message();
  }
}

TEST(ConfigTest, RobotConfigUsesHardware) {
  auto c = LoadConfig(SourceDir() + "/etc/omninav.toml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_FALSE(c->simulation());
  EXPECT_EQ(c->camera.driver, CameraConfig::Driver::kV4l2);
  EXPECT_EQ(c->can.driver, CanConfig::Driver::kSocketCan);
  EXPECT_EQ(c->can.interface, "can0");
  EXPECT_EQ(c->daemon.socket_mode, 0660u);
  EXPECT_TRUE(c->daemon.realtime);
}

TEST(ConfigTest, SimConfigResolvesTheWorldNextToTheFile) {
  auto c = LoadConfig(SourceDir() + "/etc/omninav-sim.toml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_TRUE(c->simulation());
  EXPECT_EQ(c->sim.world_path, SourceDir() + "/etc/worlds/apartment.json");
  EXPECT_EQ(c->sim.seed, 1u);
}

TEST(ConfigTest, EmptyTextGivesDefaultsForARobot) {
  auto c = ParseConfig("", "empty.toml", "/tmp");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_DOUBLE_EQ(c->daemon.control_rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(c->nav.match_ratio, 0.7);
  EXPECT_FALSE(c->simulation());
}

TEST(ConfigTest, TypedValuesAreRead) {
  auto c = ParseConfig(R"(
[daemon]
control_rate_hz = 50
allowed_gids = [1000, 1001]
[can]
wheel_radius_m = 0.1
left_inverted = true
[nav]
max_speed_mps = 0.25
obstacle_wait_s = 0
obstacle_leash_m = 1.2
homing_average_frames = 5
homing_average_vectors = true
homing_min_speed_mps = 0.03
homing_weak_view_min_matches = 6
homing_weak_view_odometry_m = 0.2
homing_plateau_after_s = 15
homing_plateau_frames = 12
homing_plateau_max_reference_matches = 0
side_limit_speed_mps = 0.3
side_limit_hold_s = 2.5
)",
                       "t.toml", "/tmp");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_DOUBLE_EQ(c->daemon.control_rate_hz, 50.0);  // integers are accepted for reals
  EXPECT_EQ(c->daemon.allowed_gids, (std::vector<uint32_t>{1000, 1001}));
  EXPECT_DOUBLE_EQ(c->can.wheel_radius_m, 0.1);
  EXPECT_TRUE(c->can.left_inverted);
  EXPECT_DOUBLE_EQ(c->nav.max_speed_mps, 0.25);
  EXPECT_DOUBLE_EQ(c->nav.obstacle_wait_s, 0.0);  // 0: go round at once
  EXPECT_DOUBLE_EQ(c->nav.obstacle_leash_m, 1.2);
  EXPECT_EQ(c->nav.homing_average_frames, 5);
  EXPECT_TRUE(c->nav.homing_average_vectors);
  EXPECT_DOUBLE_EQ(c->nav.homing_min_speed_mps, 0.03);
  EXPECT_EQ(c->nav.homing_weak_view_min_matches, 6);
  EXPECT_DOUBLE_EQ(c->nav.homing_weak_view_odometry_m, 0.2);
  EXPECT_DOUBLE_EQ(c->nav.homing_plateau_after_s, 15.0);
  EXPECT_EQ(c->nav.homing_plateau_frames, 12);
  EXPECT_EQ(c->nav.homing_plateau_max_reference_matches, 0);  // 0: at any node
  EXPECT_DOUBLE_EQ(c->nav.side_limit_speed_mps, 0.3);
  EXPECT_DOUBLE_EQ(c->nav.side_limit_hold_s, 2.5);
}

struct BadCase {
  const char* text;
  const char* message;  // must appear in the error
};

class BadConfigTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadConfigTest, IsRejectedWithAMessageNamingTheKey) {
  auto c = ParseConfig(GetParam().text, "bad.toml", "/tmp");
  ASSERT_FALSE(c.ok()) << GetParam().text;
  EXPECT_EQ(c.status().code(), EINVAL);
  EXPECT_THAT(c.status().message(), HasSubstr(GetParam().message));
  EXPECT_THAT(c.status().message(), HasSubstr("bad.toml"));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadConfigTest,
    ::testing::Values(
        BadCase{"[daemon]\ncontrol_rte_hz = 100\n", "[daemon] unknown key 'control_rte_hz'"},
        BadCase{"[deamon]\n", "unknown key 'deamon'"},
        BadCase{"[can]\nwheel_radius_m = -0.1\n", "[can] wheel_radius_m = -0.1: must be in (0, 1]"},
        BadCase{"[can]\nwheel_radius_m = \"big\"\n", "[can] wheel_radius_m: expected a number"},
        BadCase{"[daemon]\ncontrol_rate_hz = 0\n", "[daemon] control_rate_hz = 0: must be in"},
        BadCase{"[daemon]\nrealtime = 1\n", "[daemon] realtime: expected true or false"},
        BadCase{"[daemon]\nlog_level = \"loud\"\n", "[daemon] log_level = \"loud\": expected"},
        BadCase{"[camera]\ndriver = \"usb\"\n",
                "[camera] driver = \"usb\": expected \"v4l2\" | \"sim\""},
        BadCase{"[can]\nmaster_node_id = 128\n", "[can] master_node_id = 128: must be in [1, 127]"},
        BadCase{"[can]\nleft_node_id = 2\n", "must differ"},
        BadCase{"[can]\ncounts_per_rev = 1.5\n", "[can] counts_per_rev: expected an integer"},
        BadCase{"[stereo]\nnum_disparities = 40\n", "multiple of 16"},
        BadCase{"[stereo]\nblock_size = 8\n", "must be odd"},
        BadCase{"[nav]\nhoming_error_enter = 0.2\nhoming_error_exit = 0.1\n", "hysteresis"},
        BadCase{"[nav]\nk_alpha = 0.5\n", "[nav] k_alpha = 0.5: must be in [-100, 0]"},
        BadCase{"[nav]\nobstacle_wait_s = -1\n", "[nav] obstacle_wait_s = -1"},
        BadCase{"[nav]\nhoming_error_refine = 0.06\n", "homing_error_refine must be <="},
        BadCase{"[nav]\nobstacle_leash_m = -0.5\n", "[nav] obstacle_leash_m = -0.5"},
        BadCase{"[nav]\nhoming_average_frames = 0\n", "[nav] homing_average_frames = 0"},
        BadCase{"[nav]\nhoming_average_frames = 17\n", "[nav] homing_average_frames = 17"},
        BadCase{"[nav]\nhoming_min_speed_mps = 0.3\n", "homing_min_speed_mps must be <="},
        BadCase{"[nav]\nhoming_weak_view_min_matches = 12\n",
                "homing_weak_view_min_matches must be < homing_min_matches"},
        BadCase{"[nav]\nhoming_weak_view_odometry_m = -1\n",
                "[nav] homing_weak_view_odometry_m = -1"},
        BadCase{"[nav]\nhoming_plateau_frames = 40\n", "[nav] homing_plateau_frames = 40"},
        BadCase{"[nav]\nhoming_plateau_max_reference_matches = -1\n",
                "[nav] homing_plateau_max_reference_matches = -1"},
        BadCase{"[camera.omni]\ninner_radius_px = 300\n", "[camera.omni]"},
        BadCase{"[camera.omni]\npoly = [1, 2]\n", "[camera.omni] poly: expected an array of 3"},
        BadCase{"[camera.omni]\nimage_width_px = 800\n", "must match [camera] width_px"},
        BadCase{"[camera]\ndriver = \"sim\"\n[can]\ndriver = \"sim\"\n", "[sim] world: required"},
        BadCase{"[camera]\ndriver = \"sim\"\n[sim]\nworld = \"w.json\"\n", "both be \"sim\""},
        BadCase{"[sim]\nlighting = \"dusk\"\n", "[sim] lighting = \"dusk\""},
        BadCase{"[sim]\nspeed_up = -1\n", "[sim] speed_up = -1"},
        BadCase{"daemon = 3\n", "daemon: expected a table"},
        BadCase{"[daemon]\nallowed_uids = [-1]\n", "[daemon] allowed_uids"},
        BadCase{"[daemon\n", "bad.toml:1:"},
        BadCase{"[nav]\nmax_speed_mps = nan\n", "[nav] max_speed_mps = nan"}));

TEST(ConfigTest, AllErrorsAreReportedTogether) {
  auto c = ParseConfig("[daemon]\nfoo = 1\nbar = 2\n[can]\nwheel_radius_m = 0\n", "x.toml", "/");
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.status().message(), HasSubstr("'foo'"));
  EXPECT_THAT(c.status().message(), HasSubstr("'bar'"));
  EXPECT_THAT(c.status().message(), HasSubstr("wheel_radius_m"));
}

TEST(ConfigTest, MissingFileIsAnErrorNamingIt) {
  auto c = LoadConfig("/nonexistent/omninav.toml");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), ENOENT);
  EXPECT_THAT(c.status().message(), HasSubstr("/nonexistent/omninav.toml"));
}

TEST(ConfigTest, RelativePathsResolveAgainstTheConfigFolder) {
  EXPECT_EQ(ResolveDataPath("/abs/w.json", "/etc"), "/abs/w.json");
  // Not present anywhere: the config folder is named (that is where it was looked for first).
  EXPECT_EQ(ResolveDataPath("worlds/none.json", "/cfg"), "/cfg/worlds/none.json");
  EXPECT_EQ(ResolveDataPath("etc/omninav.toml", SourceDir()), SourceDir() + "/etc/omninav.toml");
}

}  // namespace
}  // namespace omninav

namespace omninav {
namespace {

TEST(ConfigTest, ShippedNavSectionsAreValidStateMachineParams) {
  for (const char* f : {"/etc/omninav.toml", "/etc/omninav-sim.toml"}) {
    auto c = LoadConfig(SourceDir() + f);
    ASSERT_TRUE(c.ok()) << c.status().message();
    const sm::Params p = ParamsFromConfig(*c);
    EXPECT_TRUE(p.Validate().ok()) << f << ": " << p.Validate().message();
    EXPECT_DOUBLE_EQ(p.max_speed_mps, c->nav.max_speed_mps);
    EXPECT_DOUBLE_EQ(p.eq4_k_alpha, c->nav.k_alpha);
    EXPECT_DOUBLE_EQ(p.contour_follow_timeout_s, 6.0);  // the paper's bounded contour following
  }
}

}  // namespace
}  // namespace omninav
