#include "speleo/sensors/keyframe_selector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::sensors {
namespace {

using Eigen::Vector3d;
using geometry::Pose;

constexpr double kDeg = std::numbers::pi / 180.0;

CameraIntrinsics camera() {
  CameraIntrinsics k;  // Kinect-like, 62 x 49 degree field of view
  k.max_range = 4.0;
  return k;
}

/// A camera in a tunnel along the map x axis (map: x forward, y left, z up), at (x, y) with heading yaw.
Pose tunnel_pose(double x, double y, double yaw) {
  Eigen::Matrix3d optical_to_level;  // optical z -> map x, optical x (right) -> -y, optical y (down) -> -z
  optical_to_level << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  return Pose(turn * optical_to_level, Vector3d(x, y, 0.0));
}

/// Forward along the tunnel, yaw in place through 96 degrees in 12 degree steps, then forward along the new
/// heading.
std::vector<Pose> tunnel_trajectory() {
  std::vector<Pose> poses;
  for (double x = 0.0; x <= 6.0 + 1e-9; x += 0.25) poses.push_back(tunnel_pose(x, 0.0, 0.0));
  for (int deg = 12; deg <= 96; deg += 12) poses.push_back(tunnel_pose(6.0, 0.0, deg * kDeg));
  for (double y = 0.35; y <= 3.5 + 1e-9; y += 0.35) poses.push_back(tunnel_pose(6.0, y, 96 * kDeg));
  return poses;
}

/// Independent brute force: projection-based containment and plain Monte Carlo points in each view,
/// drawn by rejection from the view's bounding box in its optical frame.
class BruteForceSelector {
 public:
  BruteForceSelector(const CameraIntrinsics& k, double lambda, bool use_union, int samples)
      : k_(k), lambda_(lambda), union_(use_union), samples_(samples) {}

  struct Result {
    bool is_keyframe;
    double fraction;
  };

  Result consider(const Pose& view) {
    const double fraction = covered_fraction(view);
    const bool key = keyframes_.empty() || fraction < lambda_;
    if (key) keyframes_.push_back(view);
    return {key, fraction};
  }

  [[nodiscard]] double covered_fraction(const Pose& view) {
    if (keyframes_.empty()) return 0.0;
    std::vector<int> hits(keyframes_.size(), 0);
    int any = 0;
    for (int n = 0; n < samples_;) {
      const Vector3d q(u_(rng_), u_(rng_), u_(rng_));  // in [-1, 1]^3, scaled below
      const double z = (q.z() + 1.0) / 2.0 * k_.max_range;
      const double x =
          q.x() * std::max(std::abs(x_edge(-0.5)), std::abs(x_edge(k_.width - 0.5))) * k_.max_range;
      const double y =
          q.y() * std::max(std::abs(y_edge(-0.5)), std::abs(y_edge(k_.height - 0.5))) * k_.max_range;
      const Vector3d p(x, y, z);
      if (!sees(Pose(), p)) continue;
      ++n;
      const Vector3d world = view.apply(p);
      bool seen = false;
      for (std::size_t j = 0; j < keyframes_.size(); ++j) {
        if (sees(keyframes_[j], world)) ++hits[j], seen = true;
      }
      any += seen;
    }
    const int best = union_ ? any : *std::max_element(hits.begin(), hits.end());
    return static_cast<double>(best) / samples_;
  }

 private:
  [[nodiscard]] double x_edge(double u) const { return (u - k_.cx) / k_.fx; }
  [[nodiscard]] double y_edge(double v) const { return (v - k_.cy) / k_.fy; }
  [[nodiscard]] bool sees(const Pose& pose, const Vector3d& x) const {
    const Vector3d q = pose.rotation().transpose() * (x - pose.translation());
    if (!(q.z() > 0.0 && q.z() <= k_.max_range)) return false;
    const double u = k_.fx * q.x() / q.z() + k_.cx;
    const double v = k_.fy * q.y() / q.z() + k_.cy;
    return u >= -0.5 && u <= k_.width - 0.5 && v >= -0.5 && v <= k_.height - 0.5;
  }

  CameraIntrinsics k_;
  double lambda_;
  bool union_;
  int samples_;
  std::vector<Pose> keyframes_;
  std::mt19937_64 rng_{77};
  std::uniform_real_distribution<double> u_{-1.0, 1.0};
};

/// Runs both selectors over the trajectory; every brute-force fraction must be clear of lambda so that the
/// decisions are determined despite sampling noise.
void expect_same_decisions(OverlapCombination combination, double fraction_tolerance, double margin) {
  const CameraIntrinsics k = camera();
  KeyframeSelectorOptions options;
  options.combination = combination;
  KeyframeSelector selector(options);
  BruteForceSelector brute(k, options.lambda, combination == OverlapCombination::union_estimate, 150000);
  int keyframes = 0, rejected = 0;
  const auto poses = tunnel_trajectory();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const KeyframeDecision got = selector.consider(Frustum(k, poses[i]));
    const auto want = brute.consider(poses[i]);
    if (i > 0) {
      ASSERT_GT(std::abs(want.fraction - options.lambda), margin)
          << "view " << i << " is too close to lambda";
    }
    EXPECT_EQ(got.is_keyframe, want.is_keyframe) << "view " << i << " fraction " << got.overlap_fraction;
    EXPECT_NEAR(got.overlap_fraction, want.fraction, fraction_tolerance) << "view " << i;
    keyframes += got.is_keyframe;
    rejected += !got.is_keyframe;
  }
  EXPECT_EQ(selector.keyframes().size(), static_cast<std::size_t>(keyframes));
  EXPECT_GE(keyframes, 5);  // the trajectory exercises both outcomes
  EXPECT_GE(rejected, 10);
}

TEST(KeyframeSelector, TheFirstViewIsAlwaysAKeyframe) {
  KeyframeSelectorOptions options;
  options.lambda = 1e-9;
  for (auto combination : {OverlapCombination::max_pairwise, OverlapCombination::union_estimate}) {
    options.combination = combination;
    KeyframeSelector selector(options);
    const auto d = selector.consider(Frustum(camera(), tunnel_pose(1, 2, 0.3)));
    EXPECT_TRUE(d.is_keyframe);
    EXPECT_EQ(d.overlap_fraction, 0.0);
    EXPECT_EQ(d.compared, 0u);
    EXPECT_FALSE(selector.consider(Frustum(camera(), tunnel_pose(1, 2, 0.3))).is_keyframe);  // fully covered
  }
}

TEST(KeyframeSelector, ForwardMotionAlongTheOpticalAxisFollowsTheCubicClosedForm) {
  // Moving s along the axis leaves the view covered by the last keyframe's pyramid cut at its base:
  // fraction (1 - s/R)^3, so a keyframe is taken once s > R (1 - cbrt(lambda)).
  const CameraIntrinsics k = camera();
  for (auto combination : {OverlapCombination::max_pairwise, OverlapCombination::union_estimate}) {
    for (double step : {0.14, 0.25, 0.35}) {
      KeyframeSelectorOptions options;
      options.combination = combination;
      KeyframeSelector selector(options);
      double last = 0.0;
      for (int i = 0; i < 40; ++i) {
        const double x = i * step;
        const KeyframeDecision d = selector.consider(Frustum(k, tunnel_pose(x, 0.0, 0.0)));
        const double expected = i == 0 ? 0.0 : std::pow(std::max(1.0 - (x - last) / k.max_range, 0.0), 3);
        const double tolerance = combination == OverlapCombination::max_pairwise ? 1e-9 : 0.015;
        EXPECT_NEAR(d.overlap_fraction, expected, tolerance) << "step " << step << " view " << i;
        ASSERT_GT(std::abs(expected - options.lambda), 0.02);  // decision unambiguous for either rule
        EXPECT_EQ(d.is_keyframe, i == 0 || expected < options.lambda) << "step " << step << " view " << i;
        if (d.is_keyframe) last = x;
      }
      // Keyframes every m steps, m the first whole number of steps beyond R (1 - cbrt(lambda)).
      const int m = static_cast<int>(std::floor(k.max_range * (1.0 - std::cbrt(options.lambda)) / step)) + 1;
      EXPECT_EQ(selector.keyframes().size(), static_cast<std::size_t>(39 / m + 1)) << "step " << step;
    }
  }
}

TEST(KeyframeSelector, MaxPairwiseDecisionsMatchABruteForceMonteCarloSelectorAlongATunnel) {
  expect_same_decisions(OverlapCombination::max_pairwise, 0.006, 0.03);
}

TEST(KeyframeSelector, UnionEstimateDecisionsMatchABruteForceMonteCarloSelectorAlongATunnel) {
  expect_same_decisions(OverlapCombination::union_estimate, 0.01, 0.015);
}

TEST(KeyframeSelector, UnionEstimateCountsJointCoverageThatMaxPairwiseIgnores) {
  // Keyframes yawed 0 and 50 degrees; a view at 25 degrees is covered by neither alone but by both together.
  const CameraIntrinsics k = camera();
  const Pose poses[] = {tunnel_pose(0, 0, 0.0), tunnel_pose(0, 0, 50 * kDeg), tunnel_pose(0, 0, 25 * kDeg)};
  BruteForceSelector brute_max(k, 0.6, false, 400000), brute_union(k, 0.6, true, 400000);
  KeyframeSelector max_sel, union_sel({.combination = OverlapCombination::union_estimate});
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(brute_max.consider(poses[i]).is_keyframe);
    EXPECT_TRUE(brute_union.consider(poses[i]).is_keyframe);
    EXPECT_TRUE(max_sel.consider(Frustum(k, poses[i])).is_keyframe);
    EXPECT_TRUE(union_sel.consider(Frustum(k, poses[i])).is_keyframe);
  }
  const double mc_max = brute_max.covered_fraction(poses[2]);
  const double mc_union = brute_union.covered_fraction(poses[2]);
  ASSERT_LT(mc_max, 0.55);
  ASSERT_GT(mc_union, 0.65);
  const auto by_max = max_sel.consider(Frustum(k, poses[2]));
  const auto by_union = union_sel.consider(Frustum(k, poses[2]));
  EXPECT_TRUE(by_max.is_keyframe);
  EXPECT_FALSE(by_union.is_keyframe);
  EXPECT_NEAR(by_max.overlap_fraction, mc_max, 0.006);
  EXPECT_NEAR(by_union.overlap_fraction, mc_union, 0.015);
  EXPECT_EQ(by_union.compared, 2u);
}

TEST(KeyframeSelector, UnionEstimateOfOneKeyframeIsCloseToTheExactPairwiseFraction) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const CameraIntrinsics k = camera();
  double worst = 0.0;
  for (int i = 0; i < 60; ++i) {
    const Pose a = tunnel_pose(0, 0, 0);
    const Pose b =
        a.compose(Pose::from_xyz_rpy(u(rng), u(rng), 1.5 * u(rng), 0.6 * u(rng), 0.6 * u(rng), 0.6 * u(rng)));
    KeyframeSelector selector({.lambda = 1.0, .combination = OverlapCombination::union_estimate});
    (void)selector.consider(Frustum(k, a));
    const Frustum view(k, b);
    const double exact = overlap_fraction(view, Frustum(k, a));
    const double estimate = selector.evaluate(view).overlap_fraction;
    worst = std::max(worst, std::abs(estimate - exact));
  }
  EXPECT_LT(worst, 0.015);
}

TEST(KeyframeSelector, EvaluateDoesNotRememberTheView) {
  KeyframeSelector selector;
  const Frustum view(camera(), tunnel_pose(0, 0, 0));
  EXPECT_TRUE(selector.evaluate(view).is_keyframe);
  EXPECT_TRUE(selector.keyframes().empty());
  EXPECT_TRUE(selector.consider(view).is_keyframe);
  EXPECT_EQ(selector.keyframes().size(), 1u);
  selector.clear();
  EXPECT_TRUE(selector.keyframes().empty());
}

TEST(KeyframeSelector, DistantKeyframesArePrunedAndMaxComparedCapsTheWork) {
  const CameraIntrinsics k = camera();
  KeyframeSelector selector;
  for (int i = 0; i < 5; ++i)
    EXPECT_TRUE(selector.consider(Frustum(k, tunnel_pose(100.0 * i, 0, 0))).is_keyframe);
  const auto lone = selector.evaluate(Frustum(k, tunnel_pose(50.0, 0, 0)));
  EXPECT_EQ(lone.compared, 0u);  // no bounding sphere reaches it
  // Three keyframes around one spot, yawed apart so none suppresses the next.
  KeyframeSelector all, capped({.max_compared = 1});
  for (double yaw : {0.0, 70.0, 140.0}) {
    EXPECT_TRUE(all.consider(Frustum(k, tunnel_pose(0, 0, yaw * kDeg))).is_keyframe);
    EXPECT_TRUE(capped.consider(Frustum(k, tunnel_pose(0, 0, yaw * kDeg))).is_keyframe);
  }
  const Frustum view(k, tunnel_pose(0.1, 0, 5 * kDeg));
  EXPECT_EQ(all.evaluate(view).compared, 3u);
  const auto capped_decision = capped.evaluate(view);
  EXPECT_EQ(capped_decision.compared, 1u);
  EXPECT_NEAR(capped_decision.overlap_fraction, all.evaluate(view).overlap_fraction,
              1e-12);  // nearest is best
}

TEST(KeyframeSelector, OptionsOutOfRangeAreRejected) {
  EXPECT_THROW(KeyframeSelector({.lambda = 0.0}), std::invalid_argument);
  EXPECT_THROW(KeyframeSelector({.lambda = 1.5}), std::invalid_argument);
  EXPECT_THROW(KeyframeSelector({.lambda = std::nan("")}), std::invalid_argument);
  EXPECT_THROW(KeyframeSelector({.union_samples = 0}), std::invalid_argument);
  EXPECT_NO_THROW(KeyframeSelector({.lambda = 1.0}));
}

}  // namespace
}  // namespace speleo::sensors
