#pragma once
/// The proxy-ray table in memory and its CPU lookup (docs/design.md §7; Bock et al., TVCG 2012;
/// seed paper §3.4). Plain data, mirrored by the GPU buffers; the lookup arithmetic is single
/// source with the shaders in shaders/shared/proxy_math.h, and shaders/proxy.glsl is the GLSL
/// twin of the lookup (lookupProxyCurve, catmullRom, proxyDeviation, proxyXi).
///
/// Per element, each non-degenerate face carries a k×k grid of points (u_a, v_b) =
/// (a/(k−1), b/(k−1)), point index p = f·k² + b·k + a, P = 6k² points. A proxy is an ordered
/// pair (p_in, p_out); its chord, straight in world space, is a curve in ξ whose deviation from
/// the ξ-chord, δ(t) = ξ(t) − [ξ_in + t(ξ_out − ξ_in)], is a uniform Catmull-Rom spline through
/// C control points at t_i = i/(C−1) with δ_0 = δ_{C−1} = 0 (not stored). The deviation is
/// taken from a per-element baseline (ProxyBaseline): the ξ-chord of docs/design.md §7, or, for
/// elements in curvilinear coordinates, the chord's exact image in the coordinates mapped to ξ
/// by an affine fit, which takes most of the curvature out of δ. The C−2 interior
/// control points of each valid proxy are one of K shared centroids (clustering); invalid
/// proxies carry kInvalidProxy.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "shaders/shared/proxy_math.h"

namespace xiray {

class Element;

/// What a segment's deviation δ(t) is measured from, per element. With x(t) = x_in +
/// t(x_out − x_in) and q(x) the coordinates of x in the element's coordinate system
/// (shaders/shared/proxy_math.h coordinatesFromWorld):
/// - XiChord: b(t) = ξ_in + t(ξ_out − ξ_in) (docs/design.md §7);
/// - Coordinates: b(t) = ξ_in + M(q(x(t)) − q_in) + t[(ξ_out − ξ_in) − M(q_out − q_in)], with M
///   the least-squares affine fit of ξ as a function of q over the element
///   (proxyBaselineMatrix). Exact at both ends like the ξ-chord, and exact everywhere when the
///   element is affine in its coordinates (a prolate or cylindrical element whose coordinates
///   are trilinear in ξ needs no δ at all). For rectangular cartesian elements both are the
///   same curve.
/// - Polynomial: b(t) = G(q(x(t))) + (1 − t)(ξ_in − G(q_in)) + t(ξ_out − G(q_out)), with G a
///   per-element polynomial approximation of the inverse map q ↦ ξ (ProxyBaselinePolynomial,
///   cache version 3). Exact at both ends; δ is only what G misses along the chord, which for
///   a smooth element is orders of magnitude below the ξ-chord's or the affine fit's δ.
///   q_in and q_out are the element's own coordinates at ξ_in and ξ_out (continuous where a
///   face collapses onto the coordinates' axis, where θ of the world point is undefined).
/// - Spline: the same with G a tensor cubic B-spline in q over the element's box (local
///   support: it follows inverse maps that are far from one polynomial, such as real CMISS
///   geometry).
enum class ProxyBaseline : uint8_t { XiChord = 0, Coordinates = 1, Polynomial = 2, Spline = 3 };
const char* toString(ProxyBaseline baseline);

/// Control points per axis of the spline baseline (GPU: shaders/shared/proxy.h).
inline constexpr int kProxyMinBaselineSpline = 4;
inline constexpr int kProxyMaxBaselineSpline = 16;
/// Largest total degree of the polynomial baseline (GPU: shaders/shared/proxy.h).
inline constexpr int kProxyMaxBaselineDegree = 6;
/// Terms T(d) = (d+1)(d+2)(d+3)/6 of a trivariate polynomial of total degree d, and T(d) or 0
/// for a table of baseline degree d (0 = none); shared with the shaders.
using pm::proxyBaselineTerms;
using pm::proxyPolynomialTerms;

/// G(q) = Σ c_abc T_a(z0) T_b(z1) T_c(z2) over a + b + c ≤ d (Chebyshev polynomials of the
/// first kind, terms ordered a, then b, then c ascending), z = (q − centre) / halfWidth, with q
/// in the element's coordinates (θ unwrapped to within π of centre's θ). The Chebyshev basis
/// is bounded by 1 on the element's box, so float evaluation on the GPU loses nothing to
/// cancellation.
/// With splineSize = n > 0 instead, G(q) = Σ c_ijk N_i(z0) N_j(z1) N_k(z2) with N the uniform
/// cubic B-splines of n control points on [−1, 1] (shaders/shared/proxy_math.h
/// proxySplineInterval).
struct ProxyBaselinePolynomial {
  int degree = 0;      ///< Chebyshev: total degree (0 for a spline)
  int splineSize = 0;  ///< B-spline: control points per axis (0 for a Chebyshev polynomial)
  Eigen::Vector3d centre{0, 0, 0};
  Eigen::Vector3d halfWidth{1, 1, 1};
  /// [T·3] coefficients, term-major (ξ1, ξ2, ξ3 of term 0, then term 1, ...).
  std::array<double, proxyPolynomialTerms(kProxyMaxBaselineDegree) * 3> coefficients{};
  /// [n³·3] spline coefficients, control point (i, j, k) at ((i·n + j)·n + k)·3.
  std::vector<double> spline;

  Eigen::Vector3d evaluate(const Eigen::Vector3d& q) const;
  /// A spline G (splineSize > 0) at q, and in `derivative` its rate of change ∇G · dq along a
  /// direction dq of q (the gradient from the B-spline weights' derivatives,
  /// shaders/shared/proxy_math.h proxySplineWeightDerivatives).
  Eigen::Vector3d evaluateSpline(const Eigen::Vector3d& q, const Eigen::Vector3d& dq,
                                 Eigen::Vector3d& derivative) const;
  /// The same for a Chebyshev G (splineSize 0): the value evaluate(q) gives, and ∇G · dq from
  /// the Chebyshev derivatives T_n' (T_n' = 2 T_{n−1} + 2z T_{n−1}' − T_{n−2}').
  /// GLSL twin: shaders/proxy.glsl proxyPolynomialJet.
  Eigen::Vector3d evaluatePolynomial(const Eigen::Vector3d& q, const Eigen::Vector3d& dq,
                                     Eigen::Vector3d& derivative) const;
};

/// The Chebyshev basis T_a(z0) T_b(z1) T_c(z2), a + b + c ≤ degree, at z, in
/// ProxyBaselinePolynomial's term order (proxyPolynomialTerms(degree) values); what evaluate
/// sums and what the fit (precompute/proxy_baseline_fit.h) solves for.
void proxyPolynomialBasis(const Eigen::Vector3d& z, int degree, double* basis);

/// Cluster index of an invalid proxy (all ones, docs/design.md §8).
inline constexpr uint32_t kInvalidProxy = 0xffffffffu;
/// Largest control-point count C the lookup supports (the hot path uses fixed arrays).
inline constexpr int kMaxControlPoints = 32;

/// Per-element precompute statistics (docs/design.md §8 /stats).
struct ProxyElementStats {
  /// Max over valid proxies and trace stations of |spline(t) − traced δ(t)| (ξ units, double).
  double fitError = 0.0;
  /// Max over valid proxies and control points of |centroid − own control point| (ξ units).
  double clusterError = 0.0;
  /// Invalid proxies / P².
  double invalidFraction = 0.0;
  /// Wall-clock seconds spent tracing and fitting the element.
  double seconds = 0.0;
};

/// Most stations of a segment's run-time curve (ProxyStations; shaders/shared/proxy.h
/// kProxyMaxStations, static_assert in runtime/gpu_proxy.cpp).
inline constexpr int kProxyMaxStations = 8;
/// The station count of tables that store none (caches before version 4): 0, ξ(t) = b(t) + δ(t)
/// at every sample, as those caches were rendered.
inline constexpr int kProxyDefaultStations = 0;

struct ProxyTable {
  // Header (docs/design.md §8 root attributes).
  std::string modelHash;  ///< core/model_hash.h text form
  std::string generator;  ///< e.g. "xiray-precompute 0.1.0"
  std::string created;    ///< ISO 8601 UTC
  /// Cache format version the table was read from (formats/proxy_cache.h); 0 = built in memory.
  int formatVersion = 0;

  // Parameters (/params).
  int facePoints = 5;     ///< k
  int controlPoints = 8;  ///< C (including the two zero end points)
  int steps = 32;         ///< M, Newton continuation steps per chord
  double tolerance = 1e-3;  ///< ξ tolerance used for clustering and the affine flag

  int elementCount = 0;
  std::vector<uint8_t> degenerate;  ///< [E·6] 1 = face degenerate
  std::vector<uint8_t> affine;      ///< [E] 1 = runtime uses the baseline alone (δ ≡ 0)
  std::vector<uint8_t> baseline;    ///< [E] ProxyBaseline of each element
  /// [E·9] M of the Coordinates baseline, row-major (ξ per unit of q); zero for XiChord.
  std::vector<double> baselineMatrix;
  /// Total degree d of the Polynomial baselines (0 when no element has one; /params attr
  /// baseline_degree, version 3).
  int baselineDegree = 0;
  /// [E·6] centre and half width of each element's box in q (zero unless Polynomial or Spline).
  std::vector<double> baselineDomain;
  /// [E·T(d)·3] coefficients of each element's G (zero unless Polynomial).
  std::vector<double> baselinePolynomial;
  /// Control points per axis n of the Spline baselines (0 when none; /params attr
  /// baseline_spline). baselineDomain is then sized too and holds each element's box.
  int baselineSplineSize = 0;
  /// [E·n³·3] coefficients of each element's spline G (zero unless Spline).
  std::vector<double> baselineSpline;
  /// [E·P·P] centroid index of proxy (e, p_in, p_out) at (e·P + p_in)·P + p_out, or
  /// kInvalidProxy. Valid proxies of affine elements index an all-zero centroid.
  std::vector<uint32_t> cluster;
  /// [K·(C−2)·3] interior control points of the centroids, float32 as stored.
  std::vector<float> centroids;
  std::vector<ProxyElementStats> stats;  ///< [E]
  /// [E] stations of each element's per-segment curve at run time (ProxyStations, 2 to
  /// kProxyMaxStations), or 0: ξ(t) = b(t) + δ(t) at every sample (/elements/stations,
  /// version 4). Empty: kProxyDefaultStations each.
  std::vector<uint8_t> stations;

  /// The station count of element `element`.
  int stationsOf(int element) const {
    return stations.empty() ? kProxyDefaultStations : int(stations[element]);
  }
  int pointsPerElement() const { return 6 * facePoints * facePoints; }
  int interiorControlPoints() const { return controlPoints - 2; }
  size_t clusterCount() const {
    return centroids.size() / (3 * static_cast<size_t>(interiorControlPoints()));
  }
  size_t proxyIndex(int element, int pointIn, int pointOut) const {
    const size_t p = pointsPerElement();
    return (static_cast<size_t>(element) * p + pointIn) * p + pointOut;
  }
  uint32_t clusterOf(int element, int pointIn, int pointOut) const {
    return cluster[proxyIndex(element, pointIn, pointOut)];
  }
  /// Interior control point i (0 ≤ i < C−2) of centroid c.
  Eigen::Vector3d centroidPoint(uint32_t c, int i) const {
    const float* v = &centroids[(static_cast<size_t>(c) * interiorControlPoints() + i) * 3];
    return {v[0], v[1], v[2]};
  }
  ProxyBaseline baselineOf(int element) const {
    return static_cast<ProxyBaseline>(baseline[element]);
  }
  Eigen::Matrix3d baselineMatrixOf(int element) const;
  /// G of a Polynomial or Spline element (degree and splineSize 0 otherwise).
  ProxyBaselinePolynomial baselinePolynomialOf(int element) const;
  /// Shapes agree with the counts (a bug check for writers and tests, not input validation).
  bool consistent() const;
};

/// The face grid point p = f·k² + b·k + a as (face, u, v).
void proxyPointFaceUv(int point, int facePoints, int& face, double& u, double& v);
/// ξ of face grid point p.
Eigen::Vector3d proxyPointXi(int point, int facePoints);

enum class ProxyLookupMode {
  Blend,    ///< 16-proxy 4-D multilinear blend (docs/design.md §7)
  Nearest,  ///< the seed's nearest proxy (shows seams; for comparison)
};
const char* toString(ProxyLookupMode mode);

enum class ProxyCurveKind {
  Curve,     ///< blended deviation spline
  Affine,    ///< affine element: δ ≡ 0, whatever the proxies' validity
  Fallback,  ///< less than half the weight is valid: the caller uses direct Newton
};

/// The deviation spline of one ray segment: the full control polygon (C points, zero ends),
/// blended once per segment. Fixed size, no allocation.
struct ProxyCurve {
  ProxyCurveKind kind = ProxyCurveKind::Fallback;
  int controlPoints = 0;
  /// Sum of the weights of valid proxies before renormalisation (1 for Nearest when valid,
  /// and for an affine element, whose proxies are not read).
  double validWeight = 0.0;
  std::array<Eigen::Vector3d, kMaxControlPoints> control;
};

/// Looks up the segment (faceIn, uvIn) → (faceOut, uvOut) of element `element`. Blend: the
/// 4 grid points around uvIn × the 4 around uvOut, weights bilinear_in × bilinear_out; invalid
/// proxies get weight 0 and the rest are renormalised; validWeight < ½ gives Fallback.
/// Nearest: the proxy of the nearest grid points; Fallback if it is invalid. A segment of an
/// affine element is Affine in both modes: its baseline serves any chord inside the element.
ProxyCurve lookupProxyCurve(const ProxyTable& table, int element, int faceIn,
                            const Eigen::Vector2d& uvIn, int faceOut,
                            const Eigen::Vector2d& uvOut,
                            ProxyLookupMode mode = ProxyLookupMode::Blend);

/// δ(t) of a curve (zero for Affine). Requires kind != Fallback.
Eigen::Vector3d proxyDeviation(const ProxyCurve& curve, double t);
/// ξ(t) = (1 − t)ξ_in + t ξ_out + δ(t) for a ξ-chord baseline. Exact at both ends
/// (δ(0) = δ(1) = 0 exactly).
Eigen::Vector3d proxyXi(const ProxyCurve& curve, const Eigen::Vector3d& xiIn,
                        const Eigen::Vector3d& xiOut, double t);

/// M of the Coordinates baseline: the least-squares fit ξ ≈ M q + m over 5³ points of the
/// element (q = Element::components(ξ), continuous in θ). Deterministic.
Eigen::Matrix3d proxyBaselineMatrix(const Element& element);

/// A segment's baseline b(t), set up once per segment from its end points (ξ and world).
struct ProxySegmentBaseline {
  ProxyBaseline kind = ProxyBaseline::XiChord;
  int coordinates = 0;  ///< shaders/shared/proxy_math.h XR_COORDINATES_*
  double focus = 1.0;
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Zero();
  Eigen::Vector3d xiIn{0, 0, 0};
  Eigen::Vector3d qIn{0, 0, 0};  ///< q(x_in)
  Eigen::Vector3d rest{0, 0, 0}; ///< (ξ_out − ξ_in) − M(q_out − q_in); ξ_out − ξ_in for XiChord
  /// Polynomial and Spline: G, and the end corrections ξ_in − G(q_in), ξ_out − G(q_out).
  ProxyBaselinePolynomial polynomial;
  Eigen::Vector3d correctionIn{0, 0, 0}, correctionOut{0, 0, 0};
};

/// The baseline of element `element`'s segment (ξ_in, x_in) → (ξ_out, x_out) under
/// `baseline` with matrix M (Coordinates) or G (Polynomial, Spline); both are ignored for
/// XiChord.
ProxySegmentBaseline proxySegmentBaseline(ProxyBaseline baseline, const Eigen::Matrix3d& matrix,
                                          const ProxyBaselinePolynomial& polynomial,
                                          const Element& element, const Eigen::Vector3d& xiIn,
                                          const Eigen::Vector3d& xiOut,
                                          const Eigen::Vector3d& xIn,
                                          const Eigen::Vector3d& xOut);
/// The same with the table's baseline and M for the element.
ProxySegmentBaseline proxySegmentBaseline(const ProxyTable& table, int element,
                                          const Element& geometry, const Eigen::Vector3d& xiIn,
                                          const Eigen::Vector3d& xiOut,
                                          const Eigen::Vector3d& xIn,
                                          const Eigen::Vector3d& xOut);
/// b(t) at the world point x = x(t) of the segment.
Eigen::Vector3d proxyBaselineXi(const ProxySegmentBaseline& baseline, double t,
                                const Eigen::Vector3d& x);
/// b(t) at x = x(t) as proxyBaselineXi, and in `derivative` b'(t) for a segment whose world
/// point moves at dx/dt = xOut − xIn: XiChord: rest; Coordinates: M q'(t) + rest; Spline:
/// ∇G · q'(t) + (correctionOut − correctionIn), with q'(t) = (∂x/∂q)⁻¹ dx/dt
/// (shaders/shared/proxy_math.h coordinatesDerivative); Polynomial: the same with the
/// Chebyshev G (ProxyBaselinePolynomial::evaluatePolynomial).
void proxyBaselineJet(const ProxySegmentBaseline& baseline, double t, const Eigen::Vector3d& x,
                      const Eigen::Vector3d& dxdt, Eigen::Vector3d& value,
                      Eigen::Vector3d& derivative);
/// δ'(t) of a curve, the derivative of its Catmull-Rom spline (zero for Affine). Requires kind
/// != Fallback.
Eigen::Vector3d proxyDeviationDerivative(const ProxyCurve& curve, double t);
/// ξ(t) = b(t) + δ(t) at x = x(t). Exact at both ends.
Eigen::Vector3d proxyXi(const ProxyCurve& curve, const ProxySegmentBaseline& baseline, double t,
                        const Eigen::Vector3d& x);

/// A segment's curve as the runtime samples it (docs/proxy-rays.md "Stations"): ξ(t_j) =
/// b(t_j) + δ(t_j) (proxyXi) and its derivative ξ'(t_j) = b'(t_j) + δ'(t_j) (proxyBaselineJet,
/// proxyDeviationDerivative) at `count` stations t_j = j/(count − 1), once per segment; every
/// sample then takes the piecewise cubic Hermite interpolant through them
/// (shaders/shared/proxy_math.h proxyHermiteStencil), no q(x) and no G. Exact at both ends,
/// O(h⁴) in between. The C++ twin of shaders/proxy.glsl ProxyStations, proxyStations,
/// proxyStationXi.
struct ProxyStations {
  int count = 0;
  std::array<Eigen::Vector3d, kProxyMaxStations> xi;
  std::array<Eigen::Vector3d, kProxyMaxStations> tangent;  ///< dξ/dt at the stations
  /// ξ(t) on the interpolant, t ∈ [0, 1].
  Eigen::Vector3d at(double t) const;
};

/// The stations (count clamped to [2, kProxyMaxStations]) of the segment from world point
/// xIn to xOut with curve `curve` (not Fallback) and baseline `baseline`.
ProxyStations proxyStations(const ProxyCurve& curve, const ProxySegmentBaseline& baseline,
                            int count, const Eigen::Vector3d& xIn, const Eigen::Vector3d& xOut);

/// Uniform Catmull-Rom spline through values[0..count−1] (three components each) at
/// t_i = i/(count−1), phantom end points by reflection (shaders/shared/proxy_math.h).
Eigen::Vector3d catmullRom(const Eigen::Vector3d* values, int count, double t);

}  // namespace xiray
