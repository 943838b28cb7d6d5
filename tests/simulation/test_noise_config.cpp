#include <gtest/gtest.h>

#include "estimator/io/input_error.h"
#include "simulator/sim/noise_config.h"
#include "tests/test_util.h"

using namespace esvio;

TEST(NoiseConfig, PresetsAndOverrides) {
  const sim::NoiseConfig d = sim::loadNoiseConfig("noisy");
  EXPECT_DOUBLE_EQ(d.noise.shot_rate_hz, 1.0);
  const auto dir = test::scratchDir();
  const std::string f = test::writeFile(dir, "n.yaml",
                                        "preset: clean\nevents:\n  C_pos: 0.3\n"
                                        "noise:\n  shot_rate_hz: 2.5\n");
  const sim::NoiseConfig c = sim::loadNoiseConfig(f);
  EXPECT_DOUBLE_EQ(c.events.C_pos, 0.3);
  EXPECT_DOUBLE_EQ(c.events.C_neg, 0.2);
  EXPECT_DOUBLE_EQ(c.noise.shot_rate_hz, 2.5);
  EXPECT_DOUBLE_EQ(c.noise.leak_rate_hz, 0.0);
}

TEST(NoiseConfig, BadFilesNameFileAndKey) {
  const auto dir = test::scratchDir();
  auto message = [&](const std::string& name, const std::string& text) {
    const std::string f = test::writeFile(dir, name, text);
    try {
      sim::loadNoiseConfig(f);
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string unknown = message("a.yaml", "noise:\n  shot_rate: 1\n");
  EXPECT_NE(unknown.find("a.yaml"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("noise.shot_rate"), std::string::npos) << unknown;
  EXPECT_NE(message("b.yaml", "events:\n  C_pos: abc\n").find("events.C_pos"), std::string::npos);
  EXPECT_NE(message("c.yaml", "noise:\n  drop_probability: 1.5\n").find("drop_probability"),
            std::string::npos);
  EXPECT_NE(message("d.yaml", "preset: loud\n").find("preset"), std::string::npos);
  EXPECT_NE(message("e.yaml", "colour: red\n").find("colour"), std::string::npos);
  EXPECT_THROW(sim::loadNoiseConfig("loud"), std::invalid_argument);
  EXPECT_THROW(sim::loadNoiseConfig((dir / "missing.yaml").string()), io::InputError);
}
