#pragma once
/// 1-D Bernstein polynomials and tensor-product Bernstein volumes (docs/design.md §3).
///
/// B_i^p(t) = C(p,i) t^i (1-t)^(p-i), i = 0..p, t ∈ [0,1]. A tensor-product Bernstein
/// volume holds control values P[i][j][k] (each with `components` entries) and evaluates
/// f(ξ) = Σ B_i^p1(ξ1) B_j^p2(ξ2) B_k^p3(ξ3) P_ijk. Evaluation never allocates.
///
/// GLSL twins: shaders/bernstein.glsl (bernstein, bernsteinWithDerivative) and
/// shaders/element.glsl (BernsteinVolume::evaluate, evaluateWithGradient).

#include <array>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace xiray {

/// Highest per-direction degree the evaluators accept. Raising it is the only change
/// needed for order 4+ (buffers below are sized from it).
inline constexpr int kMaxDegree = 3;
/// Highest number of components a Bernstein volume may have (geometry has 3, vector fields 3,
/// a few extra for tensors).
inline constexpr int kMaxComponents = 9;

/// Writes B_0^p(t) .. B_p^p(t) into b[0..p]. Requires 0 <= p <= kMaxDegree.
void bernstein(int p, double t, double* b);
/// Writes the Bernstein values into b[0..p] and their derivatives d/dt into db[0..p].
void bernsteinWithDerivative(int p, double t, double* b, double* db);

/// Per-direction degrees of a tensor-product volume.
using Degrees = std::array<int, 3>;

/// A tensor-product Bernstein volume over the unit ξ-cube, with `components` values per
/// control point. Coefficient layout: coeffs[((k*(p2+1) + j)*(p1+1) + i)*components + c].
class BernsteinVolume {
 public:
  BernsteinVolume() = default;
  /// Zero-initialised volume of the given degrees and component count.
  BernsteinVolume(Degrees degrees, int components);
  BernsteinVolume(Degrees degrees, int components, std::vector<double> coeffs);

  const Degrees& degrees() const { return degrees_; }
  int components() const { return components_; }
  /// Number of control points (p1+1)(p2+1)(p3+1).
  int controlPointCount() const;
  int index(int i, int j, int k) const {
    return (k * (degrees_[1] + 1) + j) * (degrees_[0] + 1) + i;
  }
  double& at(int i, int j, int k, int c) { return coeffs_[index(i, j, k) * components_ + c]; }
  double at(int i, int j, int k, int c) const { return coeffs_[index(i, j, k) * components_ + c]; }
  std::span<const double> coeffs() const { return coeffs_; }
  std::span<double> coeffs() { return coeffs_; }

  /// f(ξ) into value[0..components-1].
  void evaluate(const Eigen::Vector3d& xi, double* value) const;
  /// f(ξ) into value[c] and ∂f_c/∂ξ_a into gradient[c*3 + a].
  void evaluateWithGradient(const Eigen::Vector3d& xi, double* value, double* gradient) const;
  /// Per-component min and max of the control values: a bound of f over the cube
  /// (convex-hull property).
  void controlBounds(double* lo, double* hi) const;

 private:
  Degrees degrees_{0, 0, 0};
  int components_ = 0;
  std::vector<double> coeffs_;
};

}  // namespace xiray
