#include "apo/msg/validate.hpp"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "apo/msg/testing/samples.hpp"

namespace apo::msg {
namespace {

using testing::sample;

template <class T>
class ValidSampleTest : public ::testing::Test {};
using MessageTypes = ::testing::Types<Image, RangeImage, CaptureRequest, SegmentEvent, WorldModel,
                                      RelationTransition, TaskPlan, ExecutionResult, ServiceStatus>;
TYPED_TEST_SUITE(ValidSampleTest, MessageTypes);

// The reference samples are valid, so every rejection below is caused by the one change it makes.
TYPED_TEST(ValidSampleTest, ReferenceSampleIsValid) {
  EXPECT_EQ(validate(sample<TypeParam>()).error, "");
}

TEST(ValidateTest, ImageDataSizeMustMatchStepTimesHeight) {
  Image m = sample<Image>();
  m.data().pop_back();
  EXPECT_EQ(validate(m).error, "data: size 3071 != step * height = 3072");
}

TEST(ValidateTest, ImageStepShorterThanRowIsRejected) {
  Image m = sample<Image>();
  m.step(10);
  m.data().resize(10 * 48);
  EXPECT_NE(validate(m).error.find("step: step 10 shorter than a row"), std::string::npos);
}

TEST(ValidateTest, EnumOutOfRangeIsRejected) {
  Image m = sample<Image>();
  m.encoding(static_cast<PixelEncoding>(9));
  EXPECT_EQ(validate(m).error, "encoding: enum value 9 out of range");
}

// Out-of-range pixel values are "no return" by contract, not malformed samples.
TEST(ValidateTest, RangePixelsOutsideTheDepthRangeAreNoReturn) {
  RangeImage m = sample<RangeImage>();
  m.depth_m()[0] = std::nanf("");
  m.depth_m()[1] = INFINITY;
  m.depth_m()[2] = -0.5f;
  m.depth_m()[3] = 5.0f;  // beyond max_depth_m
  EXPECT_TRUE(validate(m).ok());
  for (int i = 0; i < 4; ++i) {
    EXPECT_FALSE(is_return(m.depth_m()[i], m)) << i;
  }
  EXPECT_TRUE(is_return(m.depth_m()[4], m));
}

TEST(ValidateTest, RangeImageDepthBoundsMustBeOrdered) {
  RangeImage m = sample<RangeImage>();
  m.max_depth_m(0.1f);
  EXPECT_EQ(validate(m).error, "max_depth_m: not above min_depth_m");
}

TEST(ValidateTest, RangeImageDepthCountMustMatchIntrinsics) {
  RangeImage m = sample<RangeImage>();
  m.depth_m().resize(10);
  EXPECT_EQ(validate(m).error, "depth_m: size 10 != width * height = 768");
}

TEST(ValidateTest, NanPoseIsRejectedWithItsPath) {
  WorldModel m = sample<WorldModel>();
  m.objects()[1].X_WO().position().y(std::nan(""));
  EXPECT_EQ(validate(m).error, "objects[1].X_WO.position.y: not finite");
}

TEST(ValidateTest, NonUnitQuaternionIsRejected) {
  WorldModel m = sample<WorldModel>();
  m.objects()[0].X_WO().orientation().w(0.5);
  EXPECT_NE(validate(m).error.find("objects[0].X_WO.orientation: not a unit quaternion"),
            std::string::npos);
}

TEST(ValidateTest, KeyMustEqualHeaderSegmentId) {
  WorldModel m = sample<WorldModel>();
  m.segment_id(5);
  EXPECT_EQ(validate(m).error, "segment_id: segment_id 5 differs from header.segment_id 2");
}

TEST(ValidateTest, ManipulatedInstanceMustExist) {
  WorldModel m = sample<WorldModel>();
  m.manipulated_instance_id("stick-9");
  EXPECT_EQ(validate(m).error, "manipulated_instance_id: 'stick-9' is not among the objects");
}

TEST(ValidateTest, DuplicateInstanceIdsAreRejected) {
  WorldModel m = sample<WorldModel>();
  m.objects()[2].instance_id("castle-1");
  m.manipulated_instance_id("castle-1");
  EXPECT_EQ(validate(m).error, "objects[2].instance_id: duplicate instance id");
}

TEST(ValidateTest, OversizedSequenceIsRejected) {
  WorldModel m = sample<WorldModel>();
  m.objects().resize(Limits::kMaxObjects + 1, m.objects()[0]);
  EXPECT_NE(validate(m).error.find("objects: more than 256 elements"), std::string::npos);
}

DofTriple dof_e() { return testing::dof(1, 0, 2); }

TEST(ValidateTest, DofTripleMustSumToThree) {
  RelationTransition m = sample<RelationTransition>();
  m.post().dof().constraining(1);
  EXPECT_EQ(validate(m).error, "post.dof: DOF triple 211 does not sum to 3");
}

TEST(ValidateTest, PathMustRunFromPreToPost) {
  RelationTransition m = sample<RelationTransition>();
  m.path().back().relation(RELATION_E);
  EXPECT_EQ(validate(m).error, "path: does not end at the post relation");
}

TEST(ValidateTest, ContactNormalMustBeUnit) {
  RelationTransition m = sample<RelationTransition>();
  m.post().contacts()[0].normal_W().z(2.0);
  EXPECT_NE(validate(m).error.find("post.contacts[0].normal_W: not a unit vector"),
            std::string::npos);
}

TEST(ValidateTest, FailedTransitionMaySayOnlyWhy) {
  RelationTransition m;
  m.segment_id(4);
  m.header(testing::header(4));
  m.X_WO_pre(testing::pose(0, 0, 0));
  m.X_WO_post(testing::pose(0, 0, 0));
  m.pre().dof(testing::dof(3, 0, 0));
  m.post().dof(testing::dof(3, 0, 0));
  m.status(TRANSITION_FAILED);
  EXPECT_EQ(validate(m).error, "reason: a failed transition must say why");
  m.reason("the contacts admit no consistent configuration");
  EXPECT_TRUE(validate(m).ok()) << validate(m).error;
  // An empty path and S states are accepted only because it failed.
  m.status(TRANSITION_OK);
  EXPECT_EQ(validate(m).error, "manipulated_instance_id: empty");
}

TEST(ValidateTest, FailedTransitionPathNeedNotReachThePost) {
  RelationTransition m = sample<RelationTransition>();
  m.post().relation(RELATION_E);
  m.post().dof(dof_e());
  EXPECT_EQ(validate(m).error, "path: does not end at the post relation");
  m.status(TRANSITION_FAILED);
  m.reason("no path from S to E");
  EXPECT_TRUE(validate(m).ok()) << validate(m).error;
}

TEST(ValidateTest, TransitionStatusMustBeInRange) {
  RelationTransition m = sample<RelationTransition>();
  m.status(static_cast<TransitionStatus>(2));
  EXPECT_EQ(validate(m).error, "status: enum value 2 out of range");
}

TEST(ValidateTest, OverlongTransitionReasonIsRejected) {
  RelationTransition m = sample<RelationTransition>();
  m.reason(std::string(Limits::kMaxTextLength + 1, 'r'));
  EXPECT_EQ(validate(m).error, "reason: longer than 1024 chars (1025)");
}

TEST(ValidateTest, CorrectedPosesMustBeRigid) {
  RelationTransition m = sample<RelationTransition>();
  m.world()[1].X_WO().orientation().w(0.5);
  EXPECT_NE(validate(m).error.find("world[1].X_WO.orientation: not a unit quaternion"),
            std::string::npos);
  m = sample<RelationTransition>();
  m.world()[0].X_WO_observed().position().x(std::nan(""));
  EXPECT_EQ(validate(m).error, "world[0].X_WO_observed.position.x: not finite");
}

TEST(ValidateTest, CorrectedObjectsNeedIds) {
  RelationTransition m = sample<RelationTransition>();
  m.world()[0].model_id("");
  EXPECT_EQ(validate(m).error, "world[0].model_id: empty");
  m = sample<RelationTransition>();
  m.world()[1].contacts()[0].other_instance_id("");
  EXPECT_EQ(validate(m).error, "world[1].contacts[0].other_instance_id: empty");
  m = sample<RelationTransition>();
  m.world()[1].instance_id("castle-1");
  m.world()[1].depends_on("");
  EXPECT_EQ(validate(m).error, "world[1].instance_id: duplicate instance id");
  m = sample<RelationTransition>();
  m.world()[1].depends_on("block-1");
  EXPECT_EQ(validate(m).error, "world[1].depends_on: depends on itself");
}

TEST(ValidateTest, CorrectedWorldAndRepairsAreBounded) {
  RelationTransition m = sample<RelationTransition>();
  m.world().resize(Limits::kMaxObjects + 1, m.world()[0]);
  EXPECT_NE(validate(m).error.find("world: more than 256 elements"), std::string::npos);
  m = sample<RelationTransition>();
  m.world()[0].contacts().resize(Limits::kMaxContacts + 1, m.world()[0].contacts()[0]);
  EXPECT_NE(validate(m).error.find("world[0].contacts: more than 256 elements"), std::string::npos);
  m = sample<RelationTransition>();
  m.repairs().resize(Limits::kMaxRepairs + 1, m.repairs()[0]);
  EXPECT_NE(validate(m).error.find("repairs: more than 256 elements"), std::string::npos);
}

TEST(ValidateTest, RepairsAreCheckedContacts) {
  RelationTransition m = sample<RelationTransition>();
  m.repairs()[0].contact().normal_W().z(0.5);
  EXPECT_NE(validate(m).error.find("repairs[0].contact.normal_W: not a unit vector"),
            std::string::npos);
  m = sample<RelationTransition>();
  m.repairs()[0].reason(std::string(Limits::kMaxTextLength + 1, 'r'));
  EXPECT_EQ(validate(m).error, "repairs[0].reason: longer than 1024 chars (1025)");
}

TEST(ValidateTest, PlanStepIndicesMustBeInOrder) {
  TaskPlan m = sample<TaskPlan>();
  m.steps()[1].index(5);
  EXPECT_EQ(validate(m).error, "steps[1].index: index 5 at position 1");
}

TEST(ValidateTest, FailedPlanMustSayWhy) {
  TaskPlan m = sample<TaskPlan>();
  m.status(PLAN_FAILED);
  EXPECT_EQ(validate(m).error, "reason: a failed plan must say why");
  m.reason("every grasp collides with castle-1");
  EXPECT_TRUE(validate(m).ok());
}

TEST(ValidateTest, NonVerifiedResultMustSayWhy) {
  ExecutionResult m = sample<ExecutionResult>();
  m.verdict(VERDICT_FAILED);
  EXPECT_EQ(validate(m).error, "reason: a failed or rejected result must say why");
}

TEST(ValidateTest, OverlongIdIsRejected) {
  ServiceStatus m = sample<ServiceStatus>();
  m.service(std::string(65, 'x'));
  EXPECT_EQ(validate(m).error, "service: longer than 64 chars (65)");
}

TEST(ValidateTest, SegmentEventMotionMustBeAFraction) {
  SegmentEvent m = sample<SegmentEvent>();
  m.motion_measure(1.5f);
  EXPECT_NE(validate(m).error.find("motion_measure: outside [0, 1]"), std::string::npos);
}

TEST(ValidateTest, PostSegmentCaptureNeedsSegment) {
  CaptureRequest m = sample<CaptureRequest>();
  m.header().segment_id(0);
  EXPECT_EQ(validate(m).error, "header.segment_id: a post-segment capture needs a segment id");
}

}  // namespace
}  // namespace apo::msg
