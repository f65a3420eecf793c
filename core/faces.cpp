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

namespace {

// Exact outward unit normal of a face at (u, v); where the tangents are parallel (a collapsed
// edge, the heart's apex) the normal a little inside the face; zero if none.
Eigen::Vector3d outwardNormal(const Element& el, int face, int orientation, double u, double v) {
  Eigen::Vector3d x, du, dv;
  const double d2 = el.diameter() * el.diameter();
  for (double nudge : {0.0, 1e-4, 1e-2}) {
    faceTangents(el, face, u + nudge * (0.5 - u), v + nudge * (0.5 - v), x, du, dv);
    const Eigen::Vector3d nrm = du.cross(dv);
    if (nrm.norm() > 1e-12 * d2) return double(faceNormalSign(face) * orientation) * nrm.normalized();
  }
  return Eigen::Vector3d::Zero();
}

// Per vertex of a face's n×n-vertex tessellation (diagonal (a, b)–(a+1, b+1)), the largest
// distance along the face normal between the face and the flat triangles of the cells that
// share the vertex: at each cell's centre, triangle centroids and edge midpoints, against the
// flat interpolation there (the tangential part only moves a point to another triangle).
void tessellationDeviation(const Element& el, int face, int orientation, int n,
                           const FaceVertex* grid, double* perVertex) {
  const double h = 1.0 / (n - 1);
  auto at = [&](double u, double v) { return el.worldFromXi(faceXi(face, u, v)); };
  auto g = [&](int a, int b) -> const Eigen::Vector3d& { return grid[b * n + a].xWorld; };
  std::fill(perVertex, perVertex + n * n, 0.0);
  for (int b = 0; b + 1 < n; ++b)
    for (int a = 0; a + 1 < n; ++a) {
      const Eigen::Vector3d &p00 = g(a, b), &p10 = g(a + 1, b), &p01 = g(a, b + 1),
                            &p11 = g(a + 1, b + 1);
      const double u = a * h, v = b * h;
      const Eigen::Vector3d nrm = outwardNormal(el, face, orientation, u + 0.5 * h, v + 0.5 * h);
      auto off = [&](const Eigen::Vector3d& exact, const Eigen::Vector3d& flat) {
        return std::abs((exact - flat).dot(nrm));
      };
      const double deviation = std::max(
          {off(at(u + 0.5 * h, v + 0.5 * h), 0.5 * (p00 + p11)),
           off(at(u + 2.0 * h / 3, v + h / 3), (p00 + p10 + p11) / 3.0),
           off(at(u + h / 3, v + 2.0 * h / 3), (p00 + p11 + p01) / 3.0),
           off(at(u + 0.5 * h, v), 0.5 * (p00 + p10)), off(at(u, v + 0.5 * h), 0.5 * (p00 + p01)),
           off(at(u + 0.5 * h, v + h), 0.5 * (p01 + p11)),
           off(at(u + h, v + 0.5 * h), 0.5 * (p10 + p11))});
      for (int db = 0; db < 2; ++db)
        for (int da = 0; da < 2; ++da) {
          double& d = perVertex[(b + db) * n + a + da];
          d = std::max(d, deviation);
        }
    }
}

}  // namespace

double inflateBoundaryFaces(const Model& model, int n, FaceMesh& mesh) {
  XIRAY_CHECK(n >= 2);
  const size_t perFace = size_t(n) * n;
  XIRAY_CHECK(mesh.vertices.size() % perFace == 0);
  const size_t faceCount = mesh.vertices.size() / perFace;
  const FaceAdjacency adjacency = computeFaceAdjacency(model);

  // Per face of the mesh: boundary or not; per vertex of a boundary face, its normal and δ.
  std::vector<char> boundary(faceCount, 0);
  std::vector<double> delta(mesh.vertices.size(), 0.0);
  std::vector<Eigen::Vector3d> normal(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (size_t f = 0; f < faceCount; ++f) {
    const FaceVertex& first = mesh.vertices[f * perFace];
    boundary[f] = !adjacency.neighbour[first.element][first.face].valid();
  }
  parallelFor(faceCount, 0, [&](size_t f) {
    if (!boundary[f]) return;
    FaceVertex* grid = mesh.vertices.data() + f * perFace;
    const Element& el = model.elements[grid[0].element];
    const int face = grid[0].face, orientation = elementOrientation(el);
    double* d = delta.data() + f * perFace;
    tessellationDeviation(el, face, orientation, n, grid, d);
    for (size_t i = 0; i < perFace; ++i) d[i] = 2.0 * d[i] + 1e-6 * el.diameter();
    for (int b = 0; b < n; ++b)
      for (int a = 0; a < n; ++a)
        normal[f * perFace + b * n + a] =
            outwardNormal(el, face, orientation, double(a) / (n - 1), double(b) / (n - 1));
  });

  // The vertices that can move: all of boundary faces, the rims of interior faces. Coincident
  // ones are welded (union–find over a grid of cells twice the tolerance wide).
  std::vector<uint32_t> candidates;
  for (size_t f = 0; f < faceCount; ++f)
    for (int b = 0; b < n; ++b)
      for (int a = 0; a < n; ++a)
        if (boundary[f] || a == 0 || b == 0 || a == n - 1 || b == n - 1)
          candidates.push_back(uint32_t(f * perFace + b * n + a));
  const double tolerance = 1e-7 * model.bounds().diagonal();
  const double cell = 2.0 * tolerance;
  auto keyOf = [&](const Eigen::Vector3d& x) {
    return Eigen::Vector3i(int(std::floor(x[0] / cell)), int(std::floor(x[1] / cell)),
                           int(std::floor(x[2] / cell)));
  };
  struct Keyed {
    Eigen::Vector3i key;
    uint32_t vertex;
  };
  std::vector<Keyed> keyed;
  keyed.reserve(candidates.size());
  for (uint32_t v : candidates) keyed.push_back({keyOf(mesh.vertices[v].xWorld), v});
  auto less = [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  std::sort(keyed.begin(), keyed.end(),
            [&](const Keyed& a, const Keyed& b) { return less(a.key, b.key); });
  std::vector<uint32_t> parent(mesh.vertices.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = uint32_t(i);
  auto root = [&](uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const Keyed& k : keyed) {
    const Eigen::Vector3d& x = mesh.vertices[k.vertex].xWorld;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Eigen::Vector3i nb = k.key + Eigen::Vector3i(dx, dy, dz);
          auto it = std::lower_bound(keyed.begin(), keyed.end(), nb,
                                     [&](const Keyed& a, const Eigen::Vector3i& b) {
                                       return less(a.key, b);
                                     });
          for (; it != keyed.end() && it->key == nb; ++it)
            if (it->vertex != k.vertex &&
                (mesh.vertices[it->vertex].xWorld - x).norm() <= tolerance)
              parent[root(it->vertex)] = root(k.vertex);
        }
  }

  // Per weld group: the boundary normals (distinct directions) and the largest δ.
  struct Group {
    std::vector<Eigen::Vector3d> normals;
    double delta = 0.0;
  };
  std::vector<int> groupOf(mesh.vertices.size(), -1);
  std::vector<Group> groups;
  for (uint32_t v : candidates) {
    const uint32_t r = root(v);
    if (groupOf[r] < 0) {
      groupOf[r] = int(groups.size());
      groups.emplace_back();
    }
    const size_t f = v / perFace;
    if (!boundary[f] || normal[v].isZero()) continue;
    Group& g = groups[groupOf[r]];
    g.delta = std::max(g.delta, delta[v]);
    bool seen = false;
    for (const Eigen::Vector3d& m : g.normals) seen = seen || m.dot(normal[v]) > 1.0 - 1e-9;
    if (!seen) g.normals.push_back(normal[v]);
  }
  std::vector<Eigen::Vector3d> move(groups.size(), Eigen::Vector3d::Zero());
  for (size_t i = 0; i < groups.size(); ++i) {
    const Group& g = groups[i];
    if (g.normals.empty()) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& m : g.normals) mean += m;
    if (!(mean.norm() > 1e-6)) continue;  // opposite normals (a knife edge): left in place
    mean.normalize();
    double minCos = 1.0;
    for (const Eigen::Vector3d& m : g.normals) minCos = std::min(minCos, m.dot(mean));
    move[i] = (g.delta / std::max(minCos, 0.25)) * mean;
  }
  for (uint32_t v : candidates) mesh.vertices[v].xWorld += move[groupOf[root(v)]];
  double largest = 0.0;
  for (size_t f = 0; f < faceCount; ++f)
    if (boundary[f])
      for (size_t i = 0; i < perFace; ++i) {
        mesh.vertices[f * perFace + i].boundary = true;
        largest = std::max(largest, delta[f * perFace + i]);
      }
  return largest;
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

Result<int> parseSurfaceFaces(const std::string& text) {
  if (text == "exterior") return -1;
  if (text.size() == 5 && text.compare(0, 2, "xi") == 0 && text[3] == '=' &&
      text[2] >= '1' && text[2] <= '3' && (text[4] == '0' || text[4] == '1'))
    return 2 * (text[2] - '1') + (text[4] - '0');
  return Error{"expected exterior, xi1=0, xi1=1, xi2=0, xi2=1, xi3=0 or xi3=1, found '" + text +
               "'"};
}

}  // namespace xiray
