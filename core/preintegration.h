#pragma once
/// Pre-integrated classification (docs/design.md §6; Engel, Kraus & Ertl, "High-quality
/// pre-integrated volume rendering using hardware-accelerated pixel shading", 2001, in the form
/// with one-dimensional tables): the transfer function integrated exactly between consecutive
/// points of a segment, for a field linear between them, so that a narrow band of values that
/// the ray crosses between two samples still counts (sampled classification misses it or not,
/// depending on where the samples fall: the rings of "wood grain" on band surfaces).
///
/// The continuous model is the sampled one's limit: extinction per reference step Δref
/// τ(v) = −ln(1 − a(v)) and emission τ(v)·c(v), with a and c the opacity and colour of the
/// transfer function (core/transfer_function.h). Over an interval of world length l along which
/// the field goes from v_f to v_b:
///   α = 1 − exp(−(l/Δref)·τ̄),  τ̄ = the mean of τ over [v_f, v_b],
///   colour = (the mean of τ·c) / τ̄,  C += (1 − A)·α·colour,  A += (1 − A)·α.
/// The opacity is exact (for the table's τ); the colour leaves out the attenuation inside the
/// interval (Engel et al.'s approximation), exact where the colour is constant over it.
///
/// The means come from a table (PreintegrationTable) of kPreintegrationCells cells uniform in
/// v: per cell the mean of (τ, τ·r, τ·g, τ·b) over it, integrated piece by piece between the
/// transfer function's points (4-point Gauss–Legendre on each, where a and c are linear), and
/// the prefix sums of those means. Densities are constant per cell; the table spans the
/// function's points padded by kPreintegrationPadCells cells at each end, where its end values
/// hold, and the end cells extend beyond it.
///
/// GLSL twin of PreintegrationTable::mean and compositeInterval: shaders/preintegration.glsl,
/// on the table as runtime/peeled_frame.cpp uploadTransferFunction packs it after the points;
/// compared in tests/runtime/test_gpu_differential.cpp.

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/integral.h"
#include "core/transfer_function.h"

namespace xiray {

struct PreintegrationTable {
  /// v at the start of cell 0, and cells per unit of v: cell coordinate u = (v − lo)·cellsPerUnit.
  double lo = 0.0;
  double cellsPerUnit = 1.0;
  /// kPreintegrationCells means (τ, τ·r, τ·g, τ·b), one per cell.
  std::vector<Eigen::Vector4d> cellMean;
  /// kPreintegrationCells + 1 prefix sums: prefix[i] = Σ_{j<i} cellMean[j].
  std::vector<Eigen::Vector4d> prefix;

  /// The mean of (τ, τ·r, τ·g, τ·b) over the values between vFront and vBack (either order;
  /// the cell's where both lie in one cell). NaN where either is NaN.
  Eigen::Vector4d mean(double vFront, double vBack) const;
};

/// The table of a validated transfer function with rescale = false.
PreintegrationTable buildPreintegrationTable(const TransferFunction& tf);

/// The table a render with `method` needs: tf's where pre-integrated, none where sampled.
std::optional<PreintegrationTable> preintegrationFor(IntegrationMethod method,
                                                     const TransferFunction& tf);

/// The chain of intervals along one segment: consecutive points placed (samples inside the
/// element with a field value, and the segment's ends where they are known) are joined by
/// intervals. A skipped sample (Newton fails or places it outside, the field is undefined, a
/// proxy curve leaves the element, the resample mask is off) breaks the chain; as a sampled
/// step stands for the half steps on both sides of its sample, the interval up to it is
/// replaced by half a step (at most) at the last value, and the one after it by half a step at
/// the next value. An end not known on the element (the GPU modes' unconfirmed ends) counts as
/// a skipped point. `s` is the last point placed while open, else where the gap began.
/// GLSL twin: shaders/preintegration.glsl IntervalChain, chainStep, chainEnd.
struct IntervalChain {
  double s = 0.0;
  double value = 0.0;
  bool open = false;
};

/// The interval the next point at s contributes (placed with value v, or skipped): returns
/// whether there is one, and its values and length; advances the chain.
bool chainStep(IntervalChain& chain, double s, bool placed, double v, double halfStep,
               double& front, double& back, double& length);

/// The last interval, to the segment's exit at sOut: to the exit's value vOut where
/// `exitKnown`, else half a step (at most) at the last value. False where the chain is not open.
bool chainEnd(const IntervalChain& chain, double sOut, bool exitKnown, double vOut,
              double halfStep, double& front, double& back, double& length);

/// Composites the interval from a point of value vFront to one of value vBack, lengthRatio =
/// its world length / Δref, into `accumulated` (premultiplied (C, A), as compositeSample).
/// Nothing where either value is NaN. GLSL twin: compositeInterval.
void compositeInterval(Eigen::Vector4d& accumulated, const PreintegrationTable& table,
                       double vFront, double vBack, double lengthRatio);

}  // namespace xiray
