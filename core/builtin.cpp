#include "core/builtin.h"

#include <array>
#include <charconv>
#include <cmath>
#include <numbers>

#include "core/basis_conversion.h"
#include "core/check.h"

namespace xiray {
namespace {

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Nodal Hermite values from analytic maps.
//
// A Jet is a value with three nilpotent infinitesimals ε1, ε2, ε3 (ε_a² = 0): coefficient m
// (a bit mask, bit a = ε_{a+1}) is the mixed partial derivative ∂^|m| f / Π_{a∈m} ∂ξ_a. Seeding
// the inputs as s0 + h·ε_a and evaluating an analytic map gives, in one pass and exactly (to
// rounding), all 8 Hermite nodal values of a tricubic node: value, d1, d2, d12, d3, d13, d23,
// d123, with derivatives with respect to the element's ξ (∂/∂s times the element size h).
struct Jet {
  std::array<double, 8> c{};

  Jet() = default;
  Jet(double value) { c[0] = value; }  // implicit: constants promote to jets
  static Jet variable(double value, int axis, double scale) {
    Jet j(value);
    j.c[1u << axis] = scale;
    return j;
  }
};

Jet operator+(const Jet& a, const Jet& b) {
  Jet r;
  for (int m = 0; m < 8; ++m) r.c[m] = a.c[m] + b.c[m];
  return r;
}
Jet operator-(const Jet& a, const Jet& b) {
  Jet r;
  for (int m = 0; m < 8; ++m) r.c[m] = a.c[m] - b.c[m];
  return r;
}
Jet operator-(const Jet& a) { return Jet(0.0) - a; }
Jet operator*(const Jet& a, const Jet& b) {
  Jet r;
  for (int ma = 0; ma < 8; ++ma)
    for (int mb = 0; mb < 8; ++mb)
      if ((ma & mb) == 0) r.c[ma | mb] += a.c[ma] * b.c[mb];
  return r;
}

// f(x0 + n) = f(x0) + f'(x0) n + f''(x0) n²/2 + f'''(x0) n³/6, exact since n⁴ = 0.
Jet applyTaylor(const Jet& x, double f0, double f1, double f2, double f3) {
  Jet n = x;
  n.c[0] = 0.0;
  const Jet n2 = n * n;
  const Jet n3 = n2 * n;
  Jet r(f0);
  for (int m = 1; m < 8; ++m) r.c[m] = f1 * n.c[m] + f2 / 2.0 * n2.c[m] + f3 / 6.0 * n3.c[m];
  return r;
}
Jet sin(const Jet& x) {
  const double s = std::sin(x.c[0]), co = std::cos(x.c[0]);
  return applyTaylor(x, s, co, -s, -co);
}
Jet cos(const Jet& x) {
  const double s = std::sin(x.c[0]), co = std::cos(x.c[0]);
  return applyTaylor(x, co, -s, -co, s);
}

using JetVector = std::array<Jet, 3>;

// dofs index of a Hermite/Lagrange tensor-product element: l_a is the local dof index along a.
size_t dofIndex(int l1, int l2, int l3, int n1, int n2, int components, int c) {
  return static_cast<size_t>(((l3 * n2 + l2) * n1 + l1) * components + c);
}

// ---------------------------------------------------------------------------------------------
// heart

constexpr double kHeartFocus = 42.0;              // mm
constexpr int kHeartAround = 4;                   // elements in θ (ξ1)
constexpr int kHeartAlong = 4;                    // elements in μ, apex → base (ξ2)
constexpr double kHeartBaseMu = 2.0 * kPi / 3.0;  // 120°
constexpr double kHeartDTheta = 2.0 * kPi / kHeartAround;
constexpr double kHeartDMu = kHeartBaseMu / kHeartAlong;

// Endocardial and epicardial λ(θ, μ). Every θ-dependent term carries a factor sin μ (smooth
// at the apex: sin μ·cos θ is, to first order, a Cartesian coordinate there), so λ is
// independent of θ at μ = 0 and the collapsed apex is one point per surface.
Jet heartLambdaEndo(const Jet& theta, const Jet& mu) {
  const Jet sinMu = sin(mu);
  return Jet(0.57) + 0.02 * (Jet(1.0) - cos(mu)) + 0.012 * sinMu * cos(theta) +
         0.008 * sinMu * sinMu * sin(2.0 * theta);
}
Jet heartLambdaEpi(const Jet& theta, const Jet& mu) {
  const Jet sinMu = sin(mu);
  return Jet(0.75) - 0.015 * (Jet(1.0) - cos(mu)) + 0.010 * sinMu * sin(theta) +
         0.006 * sinMu * sinMu * cos(2.0 * theta);
}

// Strain fields (end-systolic, relative to end-diastole) as analytic functions of θ, μ and the
// transmural fraction t (0 at the endocardium, 1 at the epicardium), with s = μ/μ_base (0 at
// the apex, 1 at the base). Their shape follows the normal human LV as tagged MRI measures it
// (Moore, Lugo-Olivieri, McVeigh & Zerhouni, "Three-dimensional systolic strain patterns in
// the normal human left ventricle: characterization with tagged MR imaging", Radiology 214
// (2000) 453–466): radial thickening and circumferential shortening are largest at the
// endocardium and grow from base to apex; longitudinal shortening varies little through the
// wall and grows toward the apex; the lateral wall moves a little more than the septum. Each
// is linear through the wall between an endocardial and an epicardial profile along s. θ
// enters only with a factor that vanishes at μ = 0 (continuous at the apex) and is
// 2π-periodic (continuous across the θ = 0 / 2π seam). With the seed's Figure 8 bands
// ([−0.184, −0.130], [0.017, 0.044], [0.236, 0.263]; tests/core/test_builtin.cpp):
//   radial          ≈ [−0.02, 0.34]: the blue band is a cup inside the wall, on the
//                    endocardium at the base and at mid-wall toward the apex; the green band
//                    a shell under the epicardium of the basal half that ends in a rim;
//   circumferential ≈ [−0.30, 0.06]: the red band is a mid-wall shell; the zero isosurface
//                    cuts the basal epicardium (the seed's Figure 6);
//   longitudinal    ≈ [−0.19, −0.11]: shortening everywhere, strongest at the apex.
double transmural(double endo, double epi, double t) { return endo + (epi - endo) * t; }
double radialStrain(double theta, double mu, double t) {
  const double s = mu / kHeartBaseMu;
  return transmural(0.26 + 0.08 * (1.0 - s), 0.06 * (1.0 - s), t) +
         0.02 * std::sin(mu) * std::cos(theta - 0.3);
}
double circumferentialStrain(double theta, double mu, double t) {
  const double s = mu / kHeartBaseMu;
  return transmural(-0.20 - 0.10 * (1.0 - s), 0.04 - 0.18 * (1.0 - s), t) -
         0.02 * std::sin(mu) * std::cos(theta - 0.3);
}
double longitudinalStrain(double theta, double mu, double t) {
  const double s = mu / kHeartBaseMu;
  return transmural(-0.13 - 0.06 * (1.0 - s), -0.12 - 0.06 * (1.0 - s), t) +
         0.01 * std::sin(mu) * std::cos(theta);
}

// Myocardial fibre angle (radians, measured from the circumferential direction), as CMISS
// heart models carry it: +60° at the endocardium to −60° at the epicardium, steeper toward
// the base, with a smooth variation around that vanishes at the apex.
constexpr double kDegree = kPi / 180.0;
Jet fibreAngleEndo(const Jet& theta, const Jet& mu) {
  return 60.0 * kDegree * (Jet(1.0) + 0.1 * (Jet(1.0) - cos(mu))) +
         8.0 * kDegree * sin(mu) * sin(theta);
}
Jet fibreAngleEpi(const Jet& theta, const Jet& mu) {
  return -60.0 * kDegree * (Jet(1.0) + 0.1 * (Jet(1.0) - cos(mu))) +
         5.0 * kDegree * sin(mu) * cos(theta);
}

// Fields, in this order: radial_strain, circumferential_strain, longitudinal_strain (grid,
// 11×11×6 per element), fibre_angle (nodal bicubic-linear Hermite, radians).
Model makeHeart() {
  Model model;
  model.name = "heart";
  model.source = "builtin:heart";
  // Nodes of a CMISS mesh of this layout: 4 around × 5 rows (μ = 0°, 30°, …, 120°) × 2
  // surfaces (endo, epi) = 40. As in tests/data/ex/cap_lv_16 the apex row is 4 coincident
  // nodes per surface (one per θ), not 1 collapsed node.
  model.nodeCount = static_cast<size_t>(kHeartAround) * (kHeartAlong + 1) * 2;

  const CoordinateSystem coords{CoordinateSystemType::ProlateSpheroidal, kHeartFocus};
  const std::array<Basis1D, 3> bases{Basis1D::CubicHermite, Basis1D::CubicHermite,
                                     Basis1D::LinearLagrange};
  // Orientation: components are (λ, μ, θ), a right-handed system; ξ = (θ, μ, ·) with λ along
  // ξ3 would be left-handed, so ξ3 runs from the epicardium (ξ3 = 0) to the endocardium
  // (ξ3 = 1), which makes det J > 0 (θ increasing in ξ1, μ increasing apex → base in ξ2).

  // A nodal scalar field in the geometry's basis (bicubic-linear Hermite), stored after the
  // grid fields.
  Field fibreAngle;
  fibreAngle.name = "fibre_angle";
  fibreAngle.components = 1;
  fibreAngle.representation = FieldRepresentation::Bernstein;
  for (int j = 0; j < kHeartAlong; ++j)
    for (int i = 0; i < kHeartAround; ++i) {
      // Bicubic-linear Hermite dofs of all three components (λ, μ, θ). μ and θ are linear in
      // ξ (l.Lagrange³); their Hermite dofs (value, constant slope, zero cross derivative)
      // represent that exactly.
      std::vector<double> dofs(4 * 4 * 2 * 3), angleDofs(4 * 4 * 2);
      for (int n3 = 0; n3 < 2; ++n3)
        for (int n2 = 0; n2 < 2; ++n2)
          for (int n1 = 0; n1 < 2; ++n1) {
            // Unwrapped θ: element i spans [i, i+1]·π/2, the last ends at 2π.
            const Jet theta = Jet::variable((i + n1) * kHeartDTheta, 0, kHeartDTheta);
            const Jet mu = Jet::variable((j + n2) * kHeartDMu, 1, kHeartDMu);
            const Jet lambda = n3 == 0 ? heartLambdaEpi(theta, mu) : heartLambdaEndo(theta, mu);
            const Jet angle = n3 == 0 ? fibreAngleEpi(theta, mu) : fibreAngleEndo(theta, mu);
            const Jet comps[3] = {lambda, mu, theta};
            for (int m = 0; m < 4; ++m) {
              const int l1 = 2 * n1 + (m & 1), l2 = 2 * n2 + ((m >> 1) & 1);
              for (int c = 0; c < 3; ++c) dofs[dofIndex(l1, l2, n3, 4, 4, 3, c)] = comps[c].c[m];
              angleDofs[dofIndex(l1, l2, n3, 4, 4, 1, 0)] = angle.c[m];
            }
          }
      Element e(coords, toBernstein(bases, 3, dofs));
      e.basis = basisName(bases);
      model.elements.push_back(std::move(e));
      fibreAngle.bernstein.push_back(toBernstein(bases, 1, angleDofs));
    }

  // Grid fields: 11×11×6 samples per element at ξ = (a/10, b/10, c/5).
  const std::array<int, 3> n{11, 11, 6};
  const char* names[3] = {"radial_strain", "circumferential_strain", "longitudinal_strain"};
  double (*functions[3])(double, double, double) = {radialStrain, circumferentialStrain,
                                                    longitudinalStrain};
  for (int f = 0; f < 3; ++f) {
    Field field;
    field.name = names[f];
    field.components = 1;
    field.representation = FieldRepresentation::Grid;
    for (int j = 0; j < kHeartAlong; ++j)
      for (int i = 0; i < kHeartAround; ++i) {
        GridSamples g;
        g.n = n;
        g.values.resize(static_cast<size_t>(n[0]) * n[1] * n[2]);
        for (int c = 0; c < n[2]; ++c)
          for (int b = 0; b < n[1]; ++b)
            for (int a = 0; a < n[0]; ++a) {
              const double xi1 = static_cast<double>(a) / (n[0] - 1);
              const double xi2 = static_cast<double>(b) / (n[1] - 1);
              const double xi3 = static_cast<double>(c) / (n[2] - 1);
              const double theta = (i + xi1) * kHeartDTheta;
              const double mu = (j + xi2) * kHeartDMu;
              g.values[(c * n[1] + b) * n[0] + a] = functions[f](theta, mu, 1.0 - xi3);
            }
        field.grid.push_back(std::move(g));
      }
    model.fields.push_back(std::move(field));
  }
  model.fields.push_back(std::move(fibreAngle));
  return model;
}

// ---------------------------------------------------------------------------------------------
// tongue

constexpr double kTongueLength = 60.0;  // mm, centre line from root (s1 = 0) to tip (s1 = 1)
constexpr double kTongueWidth = 45.0;   // mm at the root (s2)
constexpr double kTongueHeight = 25.0;  // mm at the root (s3)
constexpr double kTongueBend = 1.0;     // rad: the centre line turns upward by this angle

// Angle of the centre line at s1 and its frame: tangent T, up normal N, lateral e_y.
struct TongueFrame {
  Jet phi;
  JetVector tangent, normal;
};
TongueFrame tongueFrame(const Jet& s1) {
  TongueFrame f;
  f.phi = kTongueBend * s1;
  const Jet c = cos(f.phi), s = sin(f.phi);
  f.tangent = {c, Jet(0.0), s};
  f.normal = {-s, Jet(0.0), c};
  return f;
}

// F(s): a block bent upward along its length (centre line a circular arc of length 60 mm
// turning by kTongueBend), tapering toward the tip in width and height, with a domed top.
JetVector tongueMap(const Jet& s1, const Jet& s2, const Jet& s3) {
  const TongueFrame f = tongueFrame(s1);
  const double radius = kTongueLength / kTongueBend;
  // Centre line c(s1) = R (sin φ, 0, 1 − cos φ).
  const Jet sinPhi = sin(f.phi), cosPhi = cos(f.phi);
  const Jet width = kTongueWidth * (Jet(1.0) - 0.45 * s1 * s1);
  const Jet height = kTongueHeight * (Jet(1.0) - 0.4 * s1);
  const Jet across = s2 - Jet(0.5);  // −½ … ½
  const Jet up = s3 - Jet(0.5);
  // Dome: the top rises by up to 3 mm in the midline, the bottom stays flat-ish.
  const Jet dome = 3.0 * (Jet(1.0) - 4.0 * across * across) * s3;
  const Jet normalOffset = up * height + dome;
  JetVector x;
  x[0] = radius * sinPhi + normalOffset * f.normal[0];
  x[1] = across * width;
  x[2] = radius * (Jet(1.0) - cosPhi) + normalOffset * f.normal[2];
  return x;
}

// Muscle-fibre directions (unit vectors of the analytic fields; their Hermite interpolants
// are unit to within the interpolation error). Longitudinal: along the bent centre line.
// Transverse: lateral, fanning toward the tip in the tangent–lateral plane. Vertical: the up
// normal, fanning forward and backward along the length (genioglossus).
JetVector fibreLongitudinal(const Jet& s1, const Jet&, const Jet&) {
  return tongueFrame(s1).tangent;
}
JetVector fibreTransverse(const Jet& s1, const Jet& s2, const Jet&) {
  const TongueFrame f = tongueFrame(s1);
  const Jet beta = 0.4 * (2.0 * s2 - Jet(1.0)) * s1;
  const Jet cb = cos(beta), sb = sin(beta);
  return {sb * f.tangent[0], cb, sb * f.tangent[2]};
}
JetVector fibreVertical(const Jet& s1, const Jet&, const Jet&) {
  const TongueFrame f = tongueFrame(s1);
  const Jet gamma = 0.5 * (s1 - Jet(0.5));
  const Jet cg = cos(gamma), sg = sin(gamma);
  return {cg * f.normal[0] + sg * f.tangent[0], Jet(0.0), cg * f.normal[2] + sg * f.tangent[2]};
}

using TongueMap = JetVector (*)(const Jet&, const Jet&, const Jet&);

// Nodal Hermite values of an analytic map on the (N+1)³ nodes of an N×N×N split of
// s ∈ [0,1]³, derivatives with respect to element ξ (element size h = 1/N). Computed once per
// node, so shared nodes give every element the same dofs (C¹ across faces).
std::vector<JetVector> nodalValues(TongueMap map, int elements) {
  const int nodes = elements + 1;
  const double h = 1.0 / elements;
  std::vector<JetVector> values(static_cast<size_t>(nodes) * nodes * nodes);
  for (int c = 0; c < nodes; ++c)
    for (int b = 0; b < nodes; ++b)
      for (int a = 0; a < nodes; ++a) {
        const Jet s1 = Jet::variable(static_cast<double>(a) / elements, 0, h);
        const Jet s2 = Jet::variable(static_cast<double>(b) / elements, 1, h);
        const Jet s3 = Jet::variable(static_cast<double>(c) / elements, 2, h);
        values[(static_cast<size_t>(c) * nodes + b) * nodes + a] = map(s1, s2, s3);
      }
  return values;
}

// Tricubic Hermite element (a, b, c) from the nodal values: 8 nodes × 8 values × 3
// components, converted exactly to Bernstein form.
BernsteinVolume tongueVolume(const std::vector<JetVector>& nodal, int elements, int a, int b,
                             int c) {
  const int nodes = elements + 1;
  std::array<double, 64 * 3> dofs;
  for (int n3 = 0; n3 < 2; ++n3)
    for (int n2 = 0; n2 < 2; ++n2)
      for (int n1 = 0; n1 < 2; ++n1) {
        const JetVector& x =
            nodal[(static_cast<size_t>(c + n3) * nodes + (b + n2)) * nodes + (a + n1)];
        for (int m = 0; m < 8; ++m) {
          const int l1 = 2 * n1 + (m & 1), l2 = 2 * n2 + ((m >> 1) & 1),
                    l3 = 2 * n3 + ((m >> 2) & 1);
          for (int comp = 0; comp < 3; ++comp)
            dofs[dofIndex(l1, l2, l3, 4, 4, 3, comp)] = x[comp].c[m];
        }
      }
  return toBernstein({Basis1D::CubicHermite, Basis1D::CubicHermite, Basis1D::CubicHermite}, 3,
                     dofs);
}

Model makeTongue(int n) {
  Model model;
  model.name = n == 4 ? "tongue" : "tongue:" + std::to_string(n);
  model.source = "builtin:" + model.name;
  model.nodeCount = static_cast<size_t>(n + 1) * (n + 1) * (n + 1);
  const std::string basis = basisName(
      std::array<Basis1D, 3>{Basis1D::CubicHermite, Basis1D::CubicHermite, Basis1D::CubicHermite});
  const char* fibreNames[3] = {"fibre_longitudinal", "fibre_transverse", "fibre_vertical"};
  const TongueMap fibreMaps[3] = {fibreLongitudinal, fibreTransverse, fibreVertical};
  const std::vector<JetVector> geometry = nodalValues(tongueMap, n);
  std::vector<JetVector> fibreNodal[3];
  std::vector<Field> fibres(3);
  for (int f = 0; f < 3; ++f) {
    fibreNodal[f] = nodalValues(fibreMaps[f], n);
    fibres[f].name = fibreNames[f];
    fibres[f].components = 3;
    fibres[f].componentNames = {"x", "y", "z"};
    fibres[f].representation = FieldRepresentation::Bernstein;
    fibres[f].bernstein.reserve(static_cast<size_t>(n) * n * n);
  }
  model.elements.reserve(static_cast<size_t>(n) * n * n);
  // Element order: ξ1 (length) fastest, then ξ2 (width), then ξ3 (height).
  for (int c = 0; c < n; ++c)
    for (int b = 0; b < n; ++b)
      for (int a = 0; a < n; ++a) {
        Element e(CoordinateSystem{}, tongueVolume(geometry, n, a, b, c));
        e.basis = basis;
        model.elements.push_back(std::move(e));
        for (int f = 0; f < 3; ++f)
          fibres[f].bernstein.push_back(tongueVolume(fibreNodal[f], n, a, b, c));
      }
  model.fields = std::move(fibres);
  return model;
}

}  // namespace

std::vector<std::string> builtinModelNames() { return {"heart", "tongue", "tongue:N"}; }

Result<Model> makeBuiltinModel(const std::string& name) {
  std::string key = name;
  const std::string prefix = "builtin:";
  if (key.rfind(prefix, 0) == 0) key = key.substr(prefix.size());
  if (key == "heart") return makeHeart();
  if (key == "tongue") return makeTongue(4);
  const std::string tonguePrefix = "tongue:";
  if (key.rfind(tonguePrefix, 0) == 0) {
    const std::string digits = key.substr(tonguePrefix.size());
    int n = 0;
    const char* end = digits.data() + digits.size();
    const auto [ptr, ec] = std::from_chars(digits.data(), end, n);
    if (digits.empty() || ec != std::errc() || ptr != end || n < 1 || n > 64)
      return Error{"built-in model '" + name +
                   "': expected tongue:N with N an integer from 1 to 64, found '" + digits + "'"};
    return makeTongue(n);
  }
  std::string known;
  for (const std::string& k : builtinModelNames()) known += (known.empty() ? "" : ", ") + k;
  return Error{"unknown built-in model '" + name + "': expected one of " + known +
               " (optionally prefixed by 'builtin:')"};
}

}  // namespace xiray
