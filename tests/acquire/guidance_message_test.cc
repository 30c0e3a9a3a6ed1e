// The live estimate as the protocol's G (guidance_message.h): a solution the quality gate
// rejected is published with its reason and suspects and with no figure read as met.

#include "rigcal/acquire/guidance_message.h"

#include <gtest/gtest.h>

#include "rigcal/acquire/control_protocol.h"

namespace rigcal {
namespace {

RigConfig two_camera_rig() {
  RigConfig rig;
  rig.name = "bench2";
  rig.master = "cam1";
  for (const char* name : {"cam1", "cam3"}) {
    CameraConfig c;
    c.name = name;
    c.backend = Backend::kFake;
    c.device = "unused";
    rig.cameras.push_back(c);
  }
  rig.quality.target_sigma_mm = 0.05;
  rig.quality.target_sigma_index = 1e-4;
  return rig;
}

// What the estimate says of a session whose figures all meet the targets: met, enough.
LiveUncertainty well_met() {
  LiveUncertainty u;
  u.state = LiveState::kSolved;
  u.global_sets = 11;
  u.rms_px = 0.1;
  u.index_estimated = true;
  u.index = 1.5;
  u.index_sigma = 5e-5;
  u.cameras = {{"cam1", true, 0, 0, 0.2, 0.3, true}, {"cam3", false, 0.02, 0.004, 0.2, 0.3, true}};
  u.has_targets = true;
  u.enough = true;
  return u;
}

TEST(GuidanceMessage, ASolvedEstimateIsPublishedAsMet) {
  LiveUncertainty u = well_met();
  u.suspect_sets = {7};
  const protocol::Guidance g = guidance_message(u, two_camera_rig());
  EXPECT_EQ(g.state, "solved");
  EXPECT_TRUE(g.enough);
  ASSERT_EQ(g.cameras.size(), 2u);
  EXPECT_TRUE(g.cameras[1].met);
  ASSERT_TRUE(g.index);
  EXPECT_TRUE(g.index->met);
  EXPECT_EQ(g.suspect_sets, std::vector<int>{7}) << "the views the solve took out";
}

// The diverged solve of issue 28: rms 71.2 px, sigma of thousands of mm. Its figures stay for
// diagnosis, but nothing of it reads as met or enough, whatever the estimator's own flags say.
TEST(GuidanceMessage, ARejectedEstimateNamesItsSuspectsAndMeetsNothing) {
  LiveUncertainty u = well_met();
  u.state = LiveState::kRejected;
  u.message = "cam3 moved between sets 10 and 11: 0.30 mm, 0.04 deg";
  u.suspect_sets = {11, 10, 11};
  u.suspect_cameras = {"cam3"};
  u.rms_px = 71.2;
  u.cameras[1].position_mm = 4400;
  u.limiting = "cam3 position 4400 mm (target 0.05 mm)";
  const protocol::Guidance g = guidance_message(u, two_camera_rig());
  EXPECT_EQ(g.state, "rejected");
  EXPECT_EQ(g.message, u.message);
  EXPECT_EQ(g.suspect_sets, (std::vector<int>{10, 11})) << "ascending, each once";
  EXPECT_EQ(g.suspect_cameras, std::vector<std::string>{"cam3"});
  EXPECT_FALSE(g.enough);
  EXPECT_EQ(g.limiting, "");
  for (const protocol::GuidanceCamera& c : g.cameras) EXPECT_FALSE(c.met) << c.name;
  ASSERT_TRUE(g.index);
  EXPECT_FALSE(g.index->met);
  EXPECT_FALSE(g.suggestion);
  EXPECT_EQ(protocol::rejection_text(g),
            "rejected: cam3 moved between sets 10 and 11: 0.30 mm, 0.04 deg; look at sets 10, 11 of cam3");
  // On the wire and back, as rigcal-ctl and the GUI read it.
  const nlohmann::json wire = nlohmann::json::parse(to_line(protocol::GuidanceEvent{g}));
  const protocol::Guidance read = protocol::read_guidance_event(wire, "guidance event").guidance;
  EXPECT_EQ(read.state, "rejected");
  EXPECT_EQ(read.suspect_sets, g.suspect_sets);
  EXPECT_EQ(protocol::rejection_text(read), protocol::rejection_text(g));
}

}  // namespace
}  // namespace rigcal
