// VTU: the Lagrange hexahedron's node numbering (see formats/vtu_lagrange.h): corners, then
// edge, face and body interiors, as vtkHigherOrderHexahedron::PointIndexFromIJK orders them.
// Neighbours: formats/vtu_reader.cpp and formats/vtu_writer.cpp.
#include "formats/vtu_lagrange.h"

namespace xiray {

int lagrangeHexPointIndex(int i, int j, int k, const std::array<int, 3>& order,
                          VtuNodeOrdering ordering) {
  const bool ib = i == 0 || i == order[0];
  const bool jb = j == 0 || j == order[1];
  const bool kb = k == 0 || k == order[2];
  const int boundaries = int(ib) + int(jb) + int(kb);
  const int e0 = order[0] - 1, e1 = order[1] - 1, e2 = order[2] - 1;  // edge-interior counts
  if (boundaries == 3) return (i ? (j ? 2 : 1) : (j ? 3 : 0)) + (k ? 4 : 0);
  int offset = 8;
  if (boundaries == 2) {
    if (!ib) return offset + (i - 1) + (j ? e0 + e1 : 0) + (k ? 2 * (e0 + e1) : 0);
    if (!jb) return offset + (j - 1) + (i ? e0 : 2 * e0 + e1) + (k ? 2 * (e0 + e1) : 0);
    // A ξ3-edge. VTK 9 orders them by the corners (0,0), (1,0), (1,1), (0,1); VTK 8 by
    // (0,0), (1,0), (0,1), (1,1).
    offset += 4 * (e0 + e1);
    const int edge = ordering == VtuNodeOrdering::Vtk9 ? (i ? (j ? 2 : 1) : (j ? 3 : 0))
                                                       : (i ? (j ? 3 : 1) : (j ? 2 : 0));
    return offset + (k - 1) + e2 * edge;
  }
  offset += 4 * (e0 + e1 + e2);
  if (boundaries == 1) {
    if (ib) return offset + (j - 1) + e1 * (k - 1) + (i ? e1 * e2 : 0);
    offset += 2 * e1 * e2;
    if (jb) return offset + (i - 1) + e0 * (k - 1) + (j ? e2 * e0 : 0);
    offset += 2 * e2 * e0;
    return offset + (i - 1) + e0 * (j - 1) + (k ? e0 * e1 : 0);
  }
  offset += 2 * (e1 * e2 + e2 * e0 + e0 * e1);
  return offset + (i - 1) + e0 * ((j - 1) + e1 * (k - 1));
}

}  // namespace xiray
