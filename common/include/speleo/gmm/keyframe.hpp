#pragma once
/// @file keyframe.hpp
/// @brief What leaves a robot: a keyframe GMM and the sensor pose it was seen from.

#include "speleo/geometry/pose.hpp"
#include "speleo/gmm/gaussian_mixture.hpp"

namespace speleo::gmm {

/// Both the mixture (means, covariances) and the sensor pose are expressed in the publishing robot's map
/// frame; the sensor pose maps the optical frame into that frame, and raytracing for occupancy goes from
/// sampled points to its translation. For a single frame fitted on its own (speleo-gmm fit) the pose is the
/// identity and the map frame is the optical frame. The support size lives in the mixture.
struct KeyframeGmm {
  GaussianMixture mixture;
  geometry::Pose sensor_pose;  ///< optical frame -> robot map frame
};

}  // namespace speleo::gmm
