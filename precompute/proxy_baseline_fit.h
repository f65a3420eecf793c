#pragma once
/// The fits of a proxy table's per-element baselines (docs/proxy-rays.md): least squares of ξ on
/// the element's coordinates q, as a Chebyshev polynomial or a cubic B-spline G
/// (core/proxy.h ProxyBaselinePolynomial, which the runtime evaluates). Only the precompute
/// fits; core evaluates.

#include "core/element.h"
#include "core/proxy.h"

namespace xiray {

/// The least-squares fit of ξ on q = Element::components(ξ) over a (2d + 3)³ grid of the
/// element's ξ box [0, 1]³ (θ continuous). Deterministic. Requires 1 ≤ degree ≤
/// kProxyMaxBaselineDegree.
ProxyBaselinePolynomial fitProxyBaselinePolynomial(const Element& element, int degree);
/// The least-squares fit of the spline G with n control points per axis on a 17³ grid of the
/// element's ξ box, with a small second-difference penalty that fixes the control points no
/// sample reaches. Deterministic. Requires kProxyMinBaselineSpline ≤ n ≤
/// kProxyMaxBaselineSpline.
ProxyBaselinePolynomial fitProxyBaselineSpline(const Element& element, int n);
/// The largest |ξ − G(components(ξ))| over a 16³ grid of the element (a check of the fit).
double proxyBaselinePolynomialResidual(const Element& element,
                                       const ProxyBaselinePolynomial& polynomial);

}  // namespace xiray
