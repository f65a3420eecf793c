#include "core/faces.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "core/check.h"
#include "core/model.h"
#include "core/parallel.h"

namespace xiray {

void faceTangents(const Element& element, int face, double u, double v, Eigen::Vector3d& xWorld,
                  Eigen::Vector3d& dXdu, Eigen::Vector3d& dXdv) {
  int ua, va;
  faceParameterAxes(face, ua, va);
  Eigen::Matrix3d j;
  element.worldAndJacobian(faceXi(face, u, v), xWorld, j);
  dXdu = j.col(ua);
  dXdv = j.col(va);
}

int faceNormalSign(int face) {
  static constexpr int kSign[6] = {-1, +1, +1, -1, -1, +1};
  return kSign[face];
}

int elementOrientation(const Element& element) {
  return element.jacobianDeterminant({0.5, 0.5, 0.5}) < 0.0 ? -1 : 1;
}

double faceArea(const Element& element, int face, int pointsPerDirection) {
  double p[8], w[8];
  gaussLegendre01(pointsPerDirection, p, w);
  double area = 0.0;
  Eigen::Vector3d x, du, dv;
  for (int b = 0; b < pointsPerDirection; ++b)
    for (int a = 0; a < pointsPerDirection; ++a) {
      faceTangents(element, face, p[a], p[b], x, du, dv);
      area += w[a] * w[b] * du.cross(dv).norm();
    }
  return area;
}

bool isDegenerateFace(const Element& element, int face, double relativeTolerance) {
  const double d = element.diameter();
  return faceArea(element, face) < relativeTolerance * d * d;
}

uint8_t degenerateFaceMask(const Element& element, double relativeTolerance) {
  uint8_t mask = 0;
  for (int f = 0; f < kFaceCount; ++f)
    if (isDegenerateFace(element, f, relativeTolerance)) mask |= uint8_t(1u << f);
  return mask;
}

std::vector<uint8_t> degenerateFaceMasks(const Model& model, double relativeTolerance) {
  std::vector<uint8_t> masks(model.elements.size());
  parallelFor(masks.size(), 0, [&](size_t e) {
    masks[e] = degenerateFaceMask(model.elements[e], relativeTolerance);
  });
  return masks;
}

Box3 faceBounds(const Element& element, int face) {
  const BernsteinVolume& g = element.geometry();
  const Degrees& p = g.degrees();
  const int axis = faceAxis(face);
  const int fixed = faceSide(face) ? p[axis] : 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (int k = 0; k <= p[2]; ++k)
    for (int j = 0; j <= p[1]; ++j)
      for (int i = 0; i <= p[0]; ++i) {
        const int idx[3] = {i, j, k};
        if (idx[axis] != fixed) continue;
        for (int c = 0; c < 3; ++c) {
          lo[c] = std::min(lo[c], g.at(i, j, k, c));
          hi[c] = std::max(hi[c], g.at(i, j, k, c));
        }
      }
  Box3 box;
  element.coordinates().boundsToCartesian(lo, hi, box.lo, box.hi);
  return box;
}

// ---------------------------------------------------------------------------------------------

FaceMesh tessellateFaces(const Model& model, int n, bool includeDegenerate) {
  XIRAY_CHECK(n >= 2);
  FaceMesh mesh;
  for (int e = 0; e < static_cast<int>(model.elements.size()); ++e) {
    const Element& el = model.elements[e];
    const int orientation = elementOrientation(el);
    for (int f = 0; f < kFaceCount; ++f) {
      if (!includeDegenerate && isDegenerateFace(el, f)) continue;
      const uint32_t first = static_cast<uint32_t>(mesh.vertices.size());
      for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
          FaceVertex v;
          v.xi = faceXi(f, double(a) / (n - 1), double(b) / (n - 1));
          v.xWorld = el.worldFromXi(v.xi);
          v.element = e;
          v.face = f;
          mesh.vertices.push_back(v);
        }
      // (a, b) → (a+1, b) → (a+1, b+1) is counter-clockwise about ∂X/∂u × ∂X/∂v.
      const bool flip = faceNormalSign(f) * orientation < 0;
      for (int b = 0; b + 1 < n; ++b)
        for (int a = 0; a + 1 < n; ++a) {
          const uint32_t i00 = first + b * n + a, i10 = i00 + 1, i01 = i00 + n, i11 = i01 + 1;
          const uint32_t tris[2][3] = {{i00, i10, i11}, {i00, i11, i01}};
          for (const auto& t : tris) {
            mesh.indices.push_back(t[0]);
            mesh.indices.push_back(flip ? t[2] : t[1]);
            mesh.indices.push_back(flip ? t[1] : t[2]);
          }
        }
    }
  }
  return mesh;
}

// ---------------------------------------------------------------------------------------------

Eigen::Vector2d FaceParameterMap::apply(const Eigen::Vector2d& uv) const {
  Eigen::Vector2d r = swap ? Eigen::Vector2d(uv[1], uv[0]) : uv;
  if (flipU) r[0] = 1.0 - r[0];
  if (flipV) r[1] = 1.0 - r[1];
  return r;
}

FaceParameterMap FaceParameterMap::inverse() const {
  // apply = F∘S with F the flips; its inverse S∘F = (S F S)∘S, and S F S swaps the flips.
  FaceParameterMap inv = *this;
  if (swap) std::swap(inv.flipU, inv.flipV);
  return inv;
}

namespace {

struct FaceRecord {
  FaceRef ref;
  Eigen::Vector3d centre;
  double key = 0.0;
  double diameter = 0.0;
  std::array<Eigen::Vector3d, 9> samples;  // 3×3 grid, index b*3 + a at (a/2, b/2)
};

FaceParameterMap parameterMap(int code) {
  return {(code & 4) != 0, (code & 1) != 0, (code & 2) != 0};
}

/// Whether face `b` equals face `a` under some parameter map; writes that map (a → b).
bool facesMatch(const FaceRecord& a, const FaceRecord& b, double tolerance,
                FaceParameterMap& aToB) {
  for (int code = 0; code < 8; ++code) {
    const FaceParameterMap m = parameterMap(code);
    bool all = true;
    for (int j = 0; j < 3 && all; ++j)
      for (int i = 0; i < 3 && all; ++i) {
        const Eigen::Vector2d uv = m.apply({0.5 * i, 0.5 * j});
        const int ib = static_cast<int>(std::lround(2.0 * uv[0]));
        const int jb = static_cast<int>(std::lround(2.0 * uv[1]));
        all = (a.samples[j * 3 + i] - b.samples[jb * 3 + ib]).norm() <= tolerance;
      }
    if (all) {
      aToB = m;
      return true;
    }
  }
  return false;
}

}  // namespace

FaceAdjacency computeFaceAdjacency(const Model& model, double relativeTolerance,
                                   double relativeAreaTolerance) {
  const int elementCount = static_cast<int>(model.elements.size());
  FaceAdjacency adj;
  adj.neighbour.assign(elementCount, {});
  adj.uvToNeighbour.assign(elementCount, {});

  // A direction that no axis-aligned mesh lines up with, so few face centres share a key.
  const Eigen::Vector3d sweep = Eigen::Vector3d(1.0, 0.5773, 0.3141).normalized();
  const std::vector<uint8_t> masks = degenerateFaceMasks(model, relativeAreaTolerance);
  std::vector<FaceRef> refs;
  double maxDiameter = 0.0;
  for (int e = 0; e < elementCount; ++e) {
    maxDiameter = std::max(maxDiameter, model.elements[e].diameter());
    for (int f = 0; f < kFaceCount; ++f) {
      if (masks[e] & (1u << f))
        adj.degenerateFaces.push_back({e, f});
      else
        refs.push_back({e, f});
    }
  }
  std::vector<FaceRecord> faces(refs.size());
  parallelFor(faces.size(), 0, [&](size_t i) {
    FaceRecord& r = faces[i];
    r.ref = refs[i];
    const Element& el = model.elements[r.ref.element];
    r.diameter = el.diameter();
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        r.samples[j * 3 + k] = el.worldFromXi(faceXi(r.ref.face, 0.5 * k, 0.5 * j));
    r.centre = r.samples[4];
    r.key = r.centre.dot(sweep);
  });
  std::sort(faces.begin(), faces.end(),
            [](const FaceRecord& a, const FaceRecord& b) { return a.key < b.key; });

  const double window = relativeTolerance * maxDiameter;
  std::vector<char> matched(faces.size(), 0);
  for (size_t i = 0; i < faces.size(); ++i) {
    if (matched[i]) continue;
    for (size_t j = i + 1; j < faces.size() && faces[j].key - faces[i].key <= window; ++j) {
      if (matched[j]) continue;
      const double tolerance =
          relativeTolerance * std::min(faces[i].diameter, faces[j].diameter);
      if ((faces[i].centre - faces[j].centre).norm() > tolerance) continue;
      FaceParameterMap m;
      if (!facesMatch(faces[i], faces[j], tolerance, m)) continue;
      matched[i] = matched[j] = 1;
      FacePair pair{faces[i].ref, faces[j].ref, m};
      if (pair.b.element < pair.a.element ||
          (pair.b.element == pair.a.element && pair.b.face < pair.a.face)) {
        std::swap(pair.a, pair.b);
        pair.aToB = m.inverse();
      }
      adj.interiorPairs.push_back(pair);
      adj.neighbour[pair.a.element][pair.a.face] = pair.b;
      adj.neighbour[pair.b.element][pair.b.face] = pair.a;
      adj.uvToNeighbour[pair.a.element][pair.a.face] = pair.aToB;
      adj.uvToNeighbour[pair.b.element][pair.b.face] = pair.aToB.inverse();
      break;
    }
  }
  for (size_t i = 0; i < faces.size(); ++i)
    if (!matched[i]) adj.boundaryFaces.push_back(faces[i].ref);
  auto byRef = [](const FaceRef& a, const FaceRef& b) {
    return a.element != b.element ? a.element < b.element : a.face < b.face;
  };
  std::sort(adj.boundaryFaces.begin(), adj.boundaryFaces.end(), byRef);
  std::sort(adj.interiorPairs.begin(), adj.interiorPairs.end(),
            [&](const FacePair& x, const FacePair& y) { return byRef(x.a, y.a); });
  return adj;
}

}  // namespace xiray
