// qp in 3D, pads closer than a pair's separation (docs/method.md, "qp in 3D"): two UAVs due at
// level pads 3.2 m apart, while a pair at sigma 1 m and 1.5 m needs 4.02 m at eps 0.01, cannot
// both be on their pads; the one due later waits over its pad until the other has landed and
// left, so both land, from every side, without a contact.
#include "ecaso/mission.h"
#include "ecaso/validation.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace {

using ecaso::Scenario;
using ecaso::UavSpec;
using ecaso::Vec2;

UavSpec Uav(const std::string& id, Vec2 start, Vec2 pad) {
  UavSpec u = ecaso::test::Uav3(id, start, 50.0, pad, 50.0);
  u.radius = 0.5;
  u.sigma = 1.0;
  u.v_max = 5.0;
  return u;
}

TEST(Qp3dLanding, UavsDueAtPadsCloserThanTheirSeparationBothLand) {
  const double gap = 3.2;
  const Vec2 pad_a(50.0, 0.0), pad_b(50.0 + gap, 0.0);
  // Head-on, converging, from either side, and from one side: every approach the pads allow.
  const std::vector<std::pair<Vec2, Vec2>> approaches{{Vec2(0.0, 0.0), Vec2(100.0 + gap, 0.0)},
                                                      {Vec2(20.0, -40.0), Vec2(80.0 + gap, -40.0)},
                                                      {Vec2(50.0, -40.0), Vec2(50.0 + gap, 40.0)},
                                                      {Vec2(0.0, -40.0), Vec2(0.0, 40.0)}};
  int flown = 0;
  for (const auto& [from_a, from_b] : approaches)
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      Scenario s;
      s.dimensions = 3;
      s.altitude = ecaso::AltitudeBand{0.0, 100.0};
      s.seed = seed;
      s.max_steps = 120;
      s.uavs = {Uav("A", from_a, pad_a), Uav("B", from_b, pad_b)};
      ASSERT_TRUE(ecaso::Validate(s).empty()) << ecaso::Validate(s).front().message;
      const ecaso::MissionResult r = ecaso::RunMission(s);
      const std::string where = "from (" + std::to_string(from_a.x()) + ", " + std::to_string(from_a.y()) + ") seed " +
                                std::to_string(seed);
      EXPECT_EQ(r.status, ecaso::MissionStatus::kCompleted) << where;
      EXPECT_EQ(r.metrics.collisions, 0) << where;
      for (const auto& uav : r.uavs) EXPECT_TRUE(uav.arrived) << uav.id << " " << where;
      // Waiting for the other to land costs a few seconds, not the stall detector's 20.
      EXPECT_LE(r.steps, ecaso::TimeBoundSteps(s.uavs, s.tau) + 10) << where;
      ++flown;
    }
  EXPECT_EQ(flown, 12);
}

}  // namespace
