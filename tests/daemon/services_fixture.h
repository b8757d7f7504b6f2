// Real panoramas for the services tests: the small world rendered by the simulator's omni camera
// at a few poses, through the same PanoramaFeatures the vision thread uses.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "daemon/services/panorama_features.h"
#include "drivers/sim/omni_renderer.h"
#include "drivers/sim/world.h"

namespace omninav::services::testing {

inline std::string SmallWorldPath() {
  return std::string(OMNINAV_TEST_SOURCE_DIR) + "/etc/worlds/small.json";
}

class Views {
 public:
  Views() {
    auto w = sim::LoadWorld(SmallWorldPath());
    EXPECT_TRUE(w.ok()) << w.status().ToString();
    world_ = std::move(*w);
    renderer_ = std::make_unique<sim::OmniRenderer>(world_, OmniCalibration{});
    auto pf = PanoramaFeatures::Create(OmniCalibration{});
    EXPECT_TRUE(pf.ok());
    features_.emplace(std::move(*pf));
  }
  FeatureSet At(double x, double y, double heading) {
    sim::SceneState scene;
    scene.light = "day";
    cv::Mat raw;
    EXPECT_TRUE(renderer_->Render({x, y, heading}, scene, raw).ok());
    auto f = features_->Extract(raw);
    EXPECT_TRUE(f.ok());
    return f.ok() ? std::move(*f) : FeatureSet{};
  }

 private:
  sim::World world_;
  std::unique_ptr<sim::OmniRenderer> renderer_;
  std::optional<PanoramaFeatures> features_;
};

}  // namespace omninav::services::testing
