// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/filters/denoise_pipeline.h"

#include <gtest/gtest.h>

#include "common/base/error.h"
#include "tests/common/filters/denoise_scenes.h"

namespace sherd {
namespace {

TEST(DenoisePipeline, StepsApplyToTheSurvivorsInOrder) {
  const auto s = testing::MakeScene(1500, 30);
  DenoiseStep components;
  components.method = DenoiseStep::Method::kComponents;
  components.components = {0.8, 100};
  DenoiseStep statistical;  // the default method
  const auto keep = DenoiseKeep(s.cloud, {components, statistical});
  // By hand: components on the whole cloud, statistics on what is left.
  const auto first = ComponentKeep(s.cloud, components.components);
  const PointCloud rest = Select(s.cloud, first);
  const auto second = StatisticalKeep(rest, statistical.statistical);
  std::vector<std::uint8_t> expected(s.cloud.size(), 0);
  for (std::size_t i = 0, j = 0; i < s.cloud.size(); ++i)
    if (first[i]) expected[i] = second[j++];
  EXPECT_EQ(keep, expected);
  const auto pr = testing::Score(s, keep);
  EXPECT_GT(pr.recall, 0.97);
  // The statistical step, run on an already clean cloud, trims its tail: precision drops.
  EXPECT_GT(pr.precision, 0.5);
  EXPECT_EQ(DenoiseKeep(s.cloud, {}), std::vector<std::uint8_t>(s.cloud.size(), 1));
}

TEST(DenoisePipeline, JsonRoundTripAndErrorsNameTheKey) {
  for (const char* m : {"statistical", "radius", "components", "kmeans"}) {
    DenoiseStep step;
    step.method = ParseMethod(m);
    step.kmeans.k_r = 1.7;
    step.radius.min_neighbors = 9;
    const auto j = DenoiseStepToJson(step);
    EXPECT_EQ(j["method"], m);
    EXPECT_EQ(DenoiseStepToJson(DenoiseStepFromJson(j, "step")), j);
  }
  EXPECT_THROW(ParseMethod("median"), InputError);
  try {
    (void)DenoiseStepFromJson({{"method", "radius"}, {"radius_mm", "wide"}}, "denoise[2]");
    ADD_FAILURE();
  } catch (const ConfigKeyError& e) {
    EXPECT_EQ(e.key(), "denoise[2].radius_mm");
  }
  try {
    (void)DenoiseStepFromJson({{"method", "statistical"}, {"k", 0}}, "denoise[0]");
    ADD_FAILURE();
  } catch (const ConfigKeyError& e) {
    EXPECT_EQ(e.key(), "denoise[0]");
    EXPECT_NE(std::string(e.what()).find("k must be"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sherd
