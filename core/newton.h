#pragma once
/// Inverse mapping ξ(x) by projected, damped Newton (docs/design.md §4), modelled on MFEM's
/// InverseElementTransformation (fem/eltrans.hpp).
///
/// Solves F(ξ) = X(ξ) − x = 0 with J = ∂X/∂ξ. Each step is clamped to the slackened box
/// [−slack, 1+slack]³ and halved while |F| grows. Where J is singular or nearly so (the
/// collapsed apex of a heart model, where one column of J vanishes on an edge) the step uses
/// the pseudo-inverse of J, which moves only in the directions the map resolves.
///
/// What is guaranteed: `Inside` is returned only with |X(ξ) − x| ≤ residualTolerance·diameter
/// and ξ in the slackened box, so a point that has no preimage in the element is never reported
/// Inside. What is not: an element that is strongly curved may send Newton from a poor seed to
/// the boundary, where a point that is inside can be reported `Outside`; seeding from the best
/// of a 3³ grid (the default) makes this rare, and callers may retry from other seeds.
///
/// GLSL twin: shaders/newton.glsl (solveJacobian, predictXi, inverseMap); the singularity
/// cut-offs and the step control (halvings, stall) of both are shaders/shared/newton_options.h.

#include <Eigen/Core>

#include "core/element.h"

namespace xiray {

enum class InitialGuess {
  Given,          ///< start from the ξ passed in
  ElementCentre,  ///< start from (½, ½, ½)
  BestOfGrid,     ///< start from the closest of a 3³ grid of points
};

enum class InverseStatus { Inside, Outside, NotConverged, Singular };

const char* toString(InverseStatus status);

struct NewtonOptions {
  InitialGuess initialGuess = InitialGuess::BestOfGrid;
  /// 16 for double precision (docs/design.md §4); 8 for float on the GPU.
  int maxIterations = 16;
  /// Convergence when |X(ξ) − x| ≤ residualTolerance · element diameter (residualToleranceAt).
  /// 1e-10 for double, 1e-6 for float.
  double residualTolerance = 1e-10;
  /// ξ may leave [0, 1] by this much (ξ units) and still count as inside.
  double xiSlack = 1e-6;
  /// Extra Newton steps after convergence, each kept only if it lowers the residual: takes ξ
  /// from the tolerance to rounding where J is ill-conditioned (next to the apex).
  int polishIterations = 2;
};

struct InverseResult {
  Eigen::Vector3d xi{0.5, 0.5, 0.5};
  InverseStatus status = InverseStatus::NotConverged;
  int iterations = 0;
  /// |X(ξ) − x| at the returned ξ (world units).
  double residual = 0.0;
  /// J(ξ) at the returned ξ (evaluated on the way; a continuation's next predictor needs it).
  Eigen::Matrix3d jacobian = Eigen::Matrix3d::Zero();
};

/// The residual below which inverseMap has converged at `target`: residualTolerance × the
/// element's diameter, but not below what double resolves there (shaders/shared/
/// newton_options.h kResidualRoundingUlps; the GLSL twin in shaders/newton.glsl inverseMap).
double residualToleranceAt(const NewtonOptions& options, const Element& element,
                           const Eigen::Vector3d& target);

/// ξ(x) in one element. `guess` is used with InitialGuess::Given.
InverseResult inverseMap(const Element& element, const Eigen::Vector3d& xWorld,
                         const NewtonOptions& options = {},
                         const Eigen::Vector3d& guess = {0.5, 0.5, 0.5});

/// Ray-coherence predictor: ξ + J(ξ)⁺·Δx, the first-order guess for the point Δx further on
/// (ξ itself where J is singular).
Eigen::Vector3d predictXi(const Element& element, const Eigen::Vector3d& xi,
                          const Eigen::Vector3d& deltaWorld);
/// The same with J(ξ) known (InverseResult::jacobian of the Newton that found ξ).
Eigen::Vector3d predictXi(const Eigen::Matrix3d& jacobian, const Eigen::Vector3d& xi,
                          const Eigen::Vector3d& deltaWorld);

/// Solves J·δ = r in the least-squares, minimum-norm sense (pseudo-inverse), closed form where
/// J is well conditioned. Returns false where J is zero to rounding.
bool solveJacobian(const Eigen::Matrix3d& jacobian, const Eigen::Vector3d& rhs,
                   Eigen::Vector3d& delta);

}  // namespace xiray
