#ifndef XIRAY_SHADERS_SHARED_PROXY_H
#define XIRAY_SHADERS_SHARED_PROXY_H
/// The `proxy` mode (docs/design.md §7 "Runtime lookup", §9): depth peeling + proxy-ray
/// interpolation per segment, Newton only for fallback segments. Shared by
/// runtime/gpu_proxy.cpp and shaders/proxy.comp (+ shaders/proxy.glsl).
///
/// GPU layout of a ProxyTable (core/proxy.h), five uniform texel buffers (uint or float
/// texels, RGBA for the vec4 ones; shaders/proxy.glsl):
/// - kBindingProxyAffine:    uint[E], 1 = affine element (the baseline alone, δ = 0);
/// - kBindingProxyClusters:  uint[E·P·P], centroid index of proxy (e, p_in, p_out) at
///                           (e·P + p_in)·P + p_out, or kProxyInvalid (P = 6k²);
/// - kBindingProxyCentroids: float[K·(C−2)·3], the interior control points of the centroids;
/// - kBindingProxyBaseline:  vec4[E·3], the rows of the element's baseline matrix M in xyz,
///                           row 0's w = its ProxyBaseline (kProxyBaseline*), row 1's w = its
///                           station count (ProxyTable::stationsOf);
/// - kBindingProxyPolynomial: vec4[E·S], S = 2 + T + n³ with T = (d+1)(d+2)(d+3)/6 for the
///                           table's baseline degree d (0 when d = 0) and n its spline size
///                           (ProxyPush::baselineDegree, baselineSpline): per element the box
///                           centre and half width in xyz, its T polynomial coefficient vectors,
///                           then its n³ spline control points (core/proxy.h
///                           ProxyBaselinePolynomial); one zero vec4 when d = n = 0.
/// k and C travel in ProxyPush. The pixel state is shaders/shared/direct.h's DirectPixelState
/// with entry.z = the entry face; the transfer function is direct's GpuTransferPoint buffer.

#include "common.h"
#include "direct.h"

XIRAY_GPU_BEGIN

XIRAY_CONST(uint, kBindingProxyAffine, 14u);
XIRAY_CONST(uint, kBindingProxyClusters, 15u);
XIRAY_CONST(uint, kBindingProxyCentroids, 16u);
/// The lookup test kernel (proxy.comp with XIRAY_PROXY_LOOKUP_TEST): items in, results out.
XIRAY_CONST(uint, kBindingProxyLookupItems, 17u);
XIRAY_CONST(uint, kBindingProxyLookupResults, 18u);
XIRAY_CONST(uint, kBindingProxyBaseline, 19u);
XIRAY_CONST(uint, kBindingProxyPolynomial, 20u);

/// ProxyBaseline::XiChord / Coordinates / Polynomial / Spline.
XIRAY_CONST(uint, kProxyBaselineXiChord, 0u);
XIRAY_CONST(uint, kProxyBaselineCoordinates, 1u);
XIRAY_CONST(uint, kProxyBaselinePolynomial, 2u);
XIRAY_CONST(uint, kProxyBaselineSpline, 3u);
/// core/proxy.h kProxyMaxBaselineDegree (static_assert in runtime/gpu_proxy.cpp).
XIRAY_CONST(int, kProxyMaxBaselineDegree, 6);

/// core/proxy.h kInvalidProxy (static_assert in runtime/gpu_proxy.cpp).
XIRAY_CONST(uint, kProxyInvalid, 0xffffffffu);
/// Largest C the shader takes (core/proxy.h allows 32; the default is 8): its per-segment control polygon is a
/// local array of this size, kept small for the shader's registers and compile time. Larger
/// tables are refused at upload (runtime/gpu_proxy.cpp).
XIRAY_CONST(int, kProxyMaxControlPoints, 10);

/// Most stations of a segment's curve (shaders/proxy.glsl proxyStations, at most
/// kProxyMaxControlPoints; core/proxy.h kProxyMaxStations, static_assert in
/// runtime/gpu_proxy.cpp).
XIRAY_CONST(int, kProxyMaxStations, 8);
#ifdef __cplusplus
static_assert(kProxyMaxStations <= kProxyMaxControlPoints);
#endif

/// ProxyLookupMode::Blend / Nearest.
XIRAY_CONST(uint, kProxyLookupBlend, 0u);
XIRAY_CONST(uint, kProxyLookupNearest, 1u);
/// ProxyCurveKind::Curve / Affine / Fallback.
XIRAY_CONST(uint, kProxyCurve, 0u);
XIRAY_CONST(uint, kProxyAffineCurve, 1u);
XIRAY_CONST(uint, kProxyFallback, 2u);

/// Counters (uint each). Indices 0..3 are direct's (kCounterActive, kCounterSamples,
/// kCounterFailures = fallback samples whose Newton failed, kCounterNewtonIterations = the
/// fallbacks' Newton iterations), and so is 6 (kCounterWalksCutShort, the fallbacks' walks).
XIRAY_CONST(uint, kCounterSegments, 4u);
XIRAY_CONST(uint, kCounterFallbackSegments, 5u);
XIRAY_CONST(uint, kProxyCounterCount, 8u);

struct ProxyPush {
  GpuCamera camera;
  float step;       ///< Δ, world units
  float stepRatio;  ///< Δ/Δref
  uint transferPointCount;
  uint lookupMode;  ///< kProxyLookup*
  uint facePoints;     ///< k
  uint controlPoints;  ///< C
  uint clusterCount;   ///< K
  uint maxIterations;  ///< fallback Newton (float)
  float residualTolerance;  ///< relative to the element diameter
  float xiSlack;
  uint baselineDegree;  ///< d of the polynomial baselines (0 = none)
  uint baselineSpline;  ///< n of the spline baselines (0 = none)
};

/// One segment of the lookup test: ids = (element, faceIn, faceOut, lookup mode),
/// uv = (u_in, v_in, u_out, v_out), xiIn.w = a station count (ProxyStations), t = four curve
/// parameters; the segment's world end points
/// in xIn.xyz, xOut.xyz, with xIn.w = the focus and xOut.w = the coordinate system code
/// (shaders/shared/proxy_math.h XR_COORDINATES_*) as a float.
struct ProxyLookupItem {
  uvec4 ids;
  vec4 uv;
  vec4 xiIn;
  vec4 xiOut;
  vec4 t;
  vec4 xIn;
  vec4 xOut;
};

/// Its result: info = (kind, valid weight); xi[i] = ξ(t_i) (proxyXi) and stationXi[i] = ξ(t_i)
/// on the stations' Hermite interpolant (proxyStations, proxyStationXi), undefined for Fallback.
struct ProxyLookupResult {
  vec4 info;
  vec4 xi[4];
  vec4 stationXi[4];
};

XIRAY_GPU_END

#ifdef __cplusplus
static_assert(sizeof(xiray::gpu::ProxyPush) == 128);
static_assert(offsetof(xiray::gpu::ProxyPush, step) == 80);
static_assert(offsetof(xiray::gpu::ProxyPush, residualTolerance) == 112);
static_assert(sizeof(xiray::gpu::ProxyLookupItem) == 112);
static_assert(sizeof(xiray::gpu::ProxyLookupResult) == 144);
#endif

#endif
