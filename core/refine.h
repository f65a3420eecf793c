#pragma once
/// Exact refinement of a model in ξ (docs/design.md §3): every element is split into
/// s1 × s2 × s3 sub-elements of the same degrees, coordinate system and basis string, by
/// restricting its Bernstein volumes (geometry and every Bernstein field) to the sub-cubes.
/// The restriction of a polynomial to a sub-interval is again a polynomial of the same degree,
/// and grid fields are restricted exactly too (refineModel), so nothing is approximated: the
/// refined model has the same geometry and fields to rounding.
/// It gives models of any size from the real ones (a 128-element tricubic heart from
/// cap_lv_16) for benchmarks, and finer elements for users whose elements are too coarse
/// for their field.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/model.h"
#include "core/result.h"

namespace xiray {

/// (p+1)×(p+1) matrix S with c' = S·c: the Bernstein coefficients over [0, 1] of the degree-p
/// polynomial with coefficients c, restricted to [a, b] ⊂ [0, 1] and reparametrised.
Eigen::MatrixXd bernsteinRestriction(int p, double a, double b);

/// `volume` restricted to the ξ box [lo, hi] (0 ≤ lo < hi ≤ 1 per axis).
BernsteinVolume restrictVolume(const BernsteinVolume& volume, const Eigen::Vector3d& lo,
                               const Eigen::Vector3d& hi);

/// `volume` with its degree raised to at least `degree` in every direction (exact).
BernsteinVolume elevateVolume(const BernsteinVolume& volume, int degree);

/// Splits every element into splits[0]·splits[1]·splits[2] sub-elements (each split ≥ 1), in
/// order element-major, then ξ3, ξ2, ξ1 of the sub-cube (ξ1 fastest). A grid field keeps its
/// n1×n2×n3 samples per sub-element, taken from the parent's trilinear interpolant: the
/// sub-lattice holds every parent lattice plane that crosses the sub-cube, so it is exact too.
/// The geometry is raised to degree `geometryDegree` in every direction where it is lower
/// (exact too; such directions are named c.Lagrange in the basis string): 3 makes a
/// bicubic-linear heart tricubic.
Result<Model> refineModel(const Model& model, const std::array<int, 3>& splits,
                          int geometryDegree = 0);

/// `grid` (a field of `components` values) restricted to the ξ box [lo, hi], as above.
GridSamples restrictGrid(const GridSamples& grid, int components, const Eigen::Vector3d& lo,
                         const Eigen::Vector3d& hi);

/// Parses "N" (every direction) or "N1,N2,N3" with every N in 1..16.
Result<std::array<int, 3>> parseRefineSplits(const std::string& text);

}  // namespace xiray
