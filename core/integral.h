#pragma once
/// The rendering integral (docs/design.md §6), the same in every mode.
///
/// Emission–absorption, front to back, along a ray r(s) = o + s·d (core/camera.h). Sample
/// positions are s_k = k·Δ, k = 0, 1, 2, …, measured from the ray origin o (the eye for a
/// perspective camera, the image plane through the eye for an orthographic one), with Δ a
/// world step. They depend on the camera and Δ only, so every mode samples the same world
/// points. A sample is taken where s_k lies in a segment's half-open interval [s_in, s_out)
/// (core/segments.h); consecutive segments that share a face therefore never sample a point
/// twice. At a sample with RGBA (c, α) from the transfer function:
///   α' = 1 − (1 − α)^(Δ/Δref)        (opacity correction to the reference step Δref)
///   C += (1 − A)·α'·c,  A += (1 − A)·α'
/// and the ray stops once A ≥ 0.995. The pixel is C + (1 − A)·background, with alpha A.
///
/// compositeSample, correctedOpacity, rayTerminated and firstSampleIndex have GLSL twins in
/// shaders/integral.glsl (written line for line, same names) for the GPU modes; keep them in
/// step. The termination opacity is shaders/shared/integral.h's, shared by both.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "core/element.h"
#include "core/result.h"
#include "core/transfer_function.h"
#include "shaders/shared/integral.h"

namespace xiray {

/// Opacity at which a ray stops (docs/design.md §6), 0.995.
using gpu::kTerminationOpacity;
/// Default step and reference step: bounding-box diagonal / kDefaultStepDivisor.
inline constexpr double kDefaultStepDivisor = 512.0;

/// Bounding-box diagonal / 512.
inline double defaultStep(const Box3& bounds) { return bounds.diagonal() / kDefaultStepDivisor; }

/// α' = 1 − (1 − α)^(stepRatio), stepRatio = Δ/Δref. GLSL twin: correctedOpacity.
inline double correctedOpacity(double alpha, double stepRatio) {
  return 1.0 - std::pow(1.0 - std::clamp(alpha, 0.0, 1.0), stepRatio);
}

/// One front-to-back compositing step. `accumulated` = (C_r, C_g, C_b, A) (premultiplied
/// colour and opacity so far); `sample` = (c_r, c_g, c_b, α) from the transfer function.
/// GLSL twin: compositeSample(inout vec4 accumulated, vec4 sample, float stepRatio).
inline void compositeSample(Eigen::Vector4d& accumulated, const Eigen::Vector4d& sample,
                            double stepRatio) {
  const double alpha = correctedOpacity(sample[3], stepRatio);
  const double weight = (1.0 - accumulated[3]) * alpha;
  accumulated[0] += weight * sample[0];
  accumulated[1] += weight * sample[1];
  accumulated[2] += weight * sample[2];
  accumulated[3] += weight;
}

/// True once the ray may stop. GLSL twin: rayTerminated.
inline bool rayTerminated(const Eigen::Vector4d& accumulated) {
  return accumulated[3] >= kTerminationOpacity;
}

/// The pixel: C + (1 − A)·background, alpha A. GLSL twin: finishRay.
inline Eigen::Vector4d finishRay(const Eigen::Vector4d& accumulated,
                                 const Eigen::Vector3d& background) {
  const double t = 1.0 - accumulated[3];
  return {accumulated[0] + t * background[0], accumulated[1] + t * background[1],
          accumulated[2] + t * background[2], accumulated[3]};
}

/// Index of the first sample s_k = k·Δ with s_k >= max(sIn, 0). Exact in floating point:
/// k·step >= sIn and (k − 1)·step < sIn for the computed products.
inline int64_t firstSampleIndex(double sIn, double step) {
  if (sIn <= 0.0) return 0;
  int64_t k = static_cast<int64_t>(std::ceil(sIn / step));
  while (k > 0 && static_cast<double>(k - 1) * step >= sIn) --k;
  while (static_cast<double>(k) * step < sIn) ++k;
  return k;
}

/// Sample position s_k = k·Δ (computed as one product, never by accumulation).
inline double samplePosition(int64_t k, double step) { return static_cast<double>(k) * step; }

/// How samples are classified (docs/design.md §6): pre-integrated over the intervals between
/// consecutive points (core/preintegration.h, the default), or the transfer function at each
/// sample (compositeSample). kIntegration* of shaders/shared/integral.h, in that order.
enum class IntegrationMethod { Preintegrated = 0, Sampled = 1 };

/// "preintegrated", "sampled".
const char* integrationMethodName(IntegrationMethod method);
/// The method of a name integrationMethodName gives; the error lists the names.
Result<IntegrationMethod> parseIntegrationMethod(const std::string& name);

/// Step settings of a render.
struct IntegralOptions {
  /// World step Δ; 0 = defaultStep(model bounds).
  double step = 0.0;
  /// Δref for the opacity correction when the transfer function gives none; 0 = defaultStep.
  double referenceStep = 0.0;
  IntegrationMethod method = IntegrationMethod::Preintegrated;
};

/// The steps a render uses, resolved from the options, the transfer function and the bounds.
struct ResolvedSteps {
  double step = 0.0;           ///< Δ (world units)
  double referenceStep = 0.0;  ///< Δref (world units)
  double stepRatio = 1.0;      ///< Δ/Δref, the exponent of the opacity correction
  IntegrationMethod method = IntegrationMethod::Preintegrated;
};

/// Δ = options.step or defaultStep(bounds); Δref = the transfer function's referenceStep,
/// else options.referenceStep, else defaultStep(bounds). Fails (with the values) where a step
/// is negative or not finite, the bounds are empty, or Δ < diagonal·1e-6 (a render would take
/// more than a million samples per diagonal).
Result<ResolvedSteps> resolveSteps(const Box3& bounds, const IntegralOptions& options,
                                   const TransferFunction& transferFunction);

}  // namespace xiray
