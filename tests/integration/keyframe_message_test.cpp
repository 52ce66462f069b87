/// @file keyframe_message_test.cpp
/// @brief KeyframeGmm <-> speleo::Keyframe: exact round trip, and every way a received sample is refused.

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "speleo/gmm/compact_codec.hpp"
#include "speleo/idl/keyframe_message.hpp"

namespace speleo::robot_agent {
namespace {

gmm::KeyframeGmm small_keyframe() {
  std::vector<gmm::Gaussian> components(3);
  for (int i = 0; i < 3; ++i) {
    components[i].weight = i == 0 ? 0.5f : 0.25f;
    components[i].mean = Eigen::Vector3f(1.0f * i, -0.5f, 2.0f + 0.1f * i);
    components[i].cov << 0.04f, 0.001f, 0.0f, 0.001f, 0.03f, 0.002f, 0.0f, 0.002f, 0.05f;
  }
  return {gmm::GaussianMixture(components, 1234), geometry::Pose::from_xyz_rpy(1, 2, 3, 0.1, 0.2, 0.3)};
}

TEST(KeyframeMessage, RoundTripKeepsEveryFloatAndTheHeader) {
  const gmm::KeyframeGmm kf = small_keyframe();
  const speleo::Keyframe msg = idl::to_message(kf, {7, 42, 1000});
  EXPECT_EQ(msg.robot_id(), 7u);
  EXPECT_EQ(msg.sequence_number(), 42u);
  EXPECT_EQ(msg.stamp_ns(), 1000u);
  EXPECT_EQ(msg.support(), 1234u);
  EXPECT_TRUE(msg.compact().empty());
  const idl::KeyframeCheck check = idl::from_message(msg);
  ASSERT_TRUE(check) << check.error;
  const gmm::GaussianMixture& back = check.value->keyframe.mixture;
  ASSERT_EQ(back.size(), kf.mixture.size());
  EXPECT_EQ(back.support_size(), 1234u);
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back.components()[i].weight, kf.mixture.components()[i].weight);
    EXPECT_EQ(back.components()[i].mean, kf.mixture.components()[i].mean);
    EXPECT_EQ(back.components()[i].cov, kf.mixture.components()[i].cov);
  }
  EXPECT_EQ(check.value->keyframe.sensor_pose.to_wire(), kf.sensor_pose.to_wire());
  EXPECT_EQ(check.value->header.sequence_number, 42u);
  EXPECT_FALSE(check.value->from_compact);
}

TEST(KeyframeMessage, CompactOnlyMessageIsDecodedFromItsBytes) {
  const speleo::Keyframe msg =
      idl::to_message(small_keyframe(), {1, 0, 0}, {.components = false, .compact = true});
  EXPECT_TRUE(msg.components().empty());
  EXPECT_EQ(msg.compact().size(), gmm::encoded_size_bytes(3));
  const idl::KeyframeCheck check = idl::from_message(msg);
  ASSERT_TRUE(check) << check.error;
  EXPECT_TRUE(check.value->from_compact);
  EXPECT_EQ(check.value->keyframe.mixture.size(), 3u);
}

TEST(KeyframeMessage, NanInAMeanIsRejectedAsNonFinite) {
  speleo::Keyframe msg = idl::to_message(small_keyframe(), {1, 0, 0});
  msg.components()[1].mean()[2] = std::numeric_limits<float>::quiet_NaN();
  const idl::KeyframeCheck check = idl::from_message(msg);
  EXPECT_FALSE(check);
  EXPECT_EQ(check.reason, idl::KeyframeRejection::kNonFinite);
}

TEST(KeyframeMessage, NanInThePoseIsRejectedAsNonFinite) {
  speleo::Keyframe msg = idl::to_message(small_keyframe(), {1, 0, 0});
  msg.sensor_pose()[4] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(idl::from_message(msg).reason, idl::KeyframeRejection::kNonFinite);
}

TEST(KeyframeMessage, CovarianceThatIsNotPositiveDefiniteIsRejected) {
  speleo::Keyframe msg = idl::to_message(small_keyframe(), {1, 0, 0});
  msg.components()[0].cov() = {1.0f, 2.0f, 0.0f, 1.0f, 0.0f, 1.0f};  // xy = 2 > sqrt(xx yy)
  const idl::KeyframeCheck check = idl::from_message(msg);
  EXPECT_EQ(check.reason, idl::KeyframeRejection::kNotPositiveDefinite) << check.error;
}

TEST(KeyframeMessage, WeightsNotSummingToOneAreRejected) {
  speleo::Keyframe msg = idl::to_message(small_keyframe(), {1, 0, 0});
  msg.components()[0].weight(0.6f);
  EXPECT_EQ(idl::from_message(msg).reason, idl::KeyframeRejection::kBadWeights);
}

TEST(KeyframeMessage, NegativeWeightIsRejected) {
  speleo::Keyframe msg = idl::to_message(small_keyframe(), {1, 0, 0});
  msg.components()[0].weight(-0.5f);
  msg.components()[1].weight(1.25f);
  msg.components()[2].weight(0.25f);
  EXPECT_EQ(idl::from_message(msg).reason, idl::KeyframeRejection::kBadWeights);
}

TEST(KeyframeMessage, MoreComponentsThanTheCapAreRejected) {
  const speleo::Keyframe msg = idl::to_message(small_keyframe(), {1, 0, 0});
  const idl::KeyframeCheck check = idl::from_message(msg, {.max_components = 2});
  EXPECT_EQ(check.reason, idl::KeyframeRejection::kTooManyComponents);
  EXPECT_NE(check.error.find("cap 2"), std::string::npos) << check.error;
}

TEST(KeyframeMessage, EmptyMessageAndZeroSupportAreRejected) {
  speleo::Keyframe empty;
  EXPECT_EQ(idl::from_message(empty).reason, idl::KeyframeRejection::kEmpty);
  speleo::Keyframe msg = idl::to_message(small_keyframe(), {1, 0, 0});
  msg.support(0);
  EXPECT_EQ(idl::from_message(msg).reason, idl::KeyframeRejection::kEmpty);
}

TEST(KeyframeMessage, CorruptCompactBytesAreRejectedEvenBesideGoodComponents) {
  speleo::Keyframe msg = idl::to_message(small_keyframe(), {1, 0, 0}, {.components = true, .compact = true});
  msg.compact()[0] = 'X';  // magic
  EXPECT_EQ(idl::from_message(msg).reason, idl::KeyframeRejection::kBadCompact);
}

TEST(KeyframeMessage, SenderRefusesAnEmptyMixtureAndAnEmptyEncoding) {
  EXPECT_THROW((void)idl::to_message({}, {1, 0, 0}), std::invalid_argument);
  EXPECT_THROW((void)idl::to_message(small_keyframe(), {1, 0, 0}, {.components = false, .compact = false}),
               std::invalid_argument);
}

TEST(KeyframeMessage, EveryRejectionReasonHasAStableName) {
  EXPECT_EQ(to_string(idl::KeyframeRejection::kNonFinite), "non_finite");
  for (std::size_t i = 0; i < idl::kKeyframeRejectionCount; ++i)
    EXPECT_NE(to_string(static_cast<idl::KeyframeRejection>(i)), "unknown");
}

}  // namespace
}  // namespace speleo::robot_agent
