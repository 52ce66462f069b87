#pragma once
/// @file reference_em.hpp
/// @brief The straightforward EM the fast fitter is measured against: every point times every
/// component, double precision, k-means++ seeding on all points, no truncation, no subsampling.

#include "speleo/gmm/em_fit.hpp"

namespace speleo::gmm {

/// Uses components, max_iterations, tolerance, covariance_regularisation, min_component_points and
/// seed from @p options; ignores the fast fitter's subsampling and truncation settings.
[[nodiscard]] FitResult fit_gmm_reference(const sensors::PointCloud& points, const EmOptions& options = {});

}  // namespace speleo::gmm
