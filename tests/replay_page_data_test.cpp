// The replay page's embedded data: sized for 1,000 UAVs x 600 steps, and its compact paths decode
// back to the trajectories within the half decimetre of their rounding.
#include "ecaso/render/mission_html.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace ecaso::render {
namespace {

std::vector<std::uint8_t> FromBase64(const std::string& text) {
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::uint8_t> out;
  std::uint32_t buffer = 0;
  int bits = 0;
  for (const char c : text) {
    if (c == '=') break;
    buffer = (buffer << 6) | static_cast<std::uint32_t>(alphabet.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((buffer >> bits) & 0xFF));
    }
  }
  return out;
}

nlohmann::json EmbeddedData(const std::string& page) {
  const std::string open = "<script id=\"mission\" type=\"application/json\">";
  const std::size_t begin = page.find(open);
  const std::size_t end = page.find("</script>", begin);
  EXPECT_NE(begin, std::string::npos);
  return nlohmann::json::parse(page.substr(begin + open.size(), end - begin - open.size()));
}

TEST(ReplayPageData, AThousandUavsOverSixHundredStepsFitAndDecode) {
  std::mt19937_64 rng(4417);
  std::uniform_real_distribution<double> start(0.0, 2000.0), step(-5.0, 5.0), noise(-1.5, 1.5);
  Scenario scenario;
  MissionResult result;
  for (int k = 0; k < 1000; ++k) {
    UavSpec uav;
    uav.id = "uav-" + std::to_string(k);
    scenario.uavs.push_back(uav);
    Trajectory trajectory;
    trajectory.id = uav.id;
    Vec2 p(start(rng), start(rng));
    for (int i = 0; i <= 600; ++i) {
      trajectory.t.push_back(i);
      trajectory.true_pos.push_back(p);
      if (i < 600) trajectory.estimate.push_back(p + Vec2(noise(rng), noise(rng)));
      p += Vec2(step(rng), step(rng));
    }
    result.trajectories.push_back(std::move(trajectory));
  }
  const std::string page = RenderMissionHtml(scenario, result);
  EXPECT_LE(page.size(), HtmlByteBound(1000, 601, 0));
  // 1,000 x 601 points, each a position and an estimate as int16 pairs in base64: about 10.7 bytes.
  EXPECT_LT(page.size(), std::size_t{8} << 20);

  const nlohmann::json data = EmbeddedData(page);
  ASSERT_EQ(data["uavs"].size(), 1000u);
  for (const std::size_t k : {std::size_t{0}, std::size_t{517}, std::size_t{999}}) {
    const nlohmann::json& uav = data["uavs"][k];
    const Trajectory& trajectory = result.trajectories[k];
    ASSERT_EQ(uav["dw"].get<int>(), 2);
    const std::vector<std::uint8_t> deltas = FromBase64(uav["d"].get<std::string>());
    const std::vector<std::uint8_t> offsets = FromBase64(uav["e"].get<std::string>());
    ASSERT_EQ(deltas.size(), 600u * 2 * 2);
    const auto int16_at = [](const std::vector<std::uint8_t>& bytes, std::size_t i) {
      return static_cast<std::int16_t>(bytes[2 * i] | (bytes[2 * i + 1] << 8));
    };
    double x = uav["x0"].get<double>(), y = uav["y0"].get<double>();
    for (std::size_t i = 0; i <= 600; ++i) {
      if (i > 0) {
        x += int16_at(deltas, 2 * (i - 1));
        y += int16_at(deltas, 2 * (i - 1) + 1);
      }
      EXPECT_NEAR(x / 10.0, trajectory.true_pos[i].x(), 0.05 + 1e-9) << k << " " << i;
      EXPECT_NEAR(y / 10.0, trajectory.true_pos[i].y(), 0.05 + 1e-9) << k << " " << i;
      if (i < 600) {
        EXPECT_NEAR((x + int16_at(offsets, 2 * i)) / 10.0, trajectory.estimate[i].x(), 0.05 + 1e-9);
        EXPECT_NEAR((y + int16_at(offsets, 2 * i + 1)) / 10.0, trajectory.estimate[i].y(), 0.05 + 1e-9);
      }
    }
  }
}

TEST(ReplayPageData, NamesCannotCloseTheScript) {
  Scenario scenario;
  scenario.name = "</script><script>alert(1)</script>";
  MissionResult result;
  const std::string page = RenderMissionHtml(scenario, result);
  EXPECT_EQ(page.find("alert(1)</script>"), std::string::npos);
  EXPECT_EQ(EmbeddedData(page)["name"].get<std::string>(), scenario.name);
}

}  // namespace
}  // namespace ecaso::render
