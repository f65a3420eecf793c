#pragma once
/// VTU: the hexahedral cells both the reader and the writer speak. The VTK cell type codes of
/// the linear and the Lagrange hexahedron, and the position of each node (i, j, k) in a
/// Lagrange hexahedron's point list, in the VTK 8 and VTK 9 numberings (formats/vtu.h says
/// which files use which).
///
/// Neighbours: formats/vtu.h (the public reader and writer API) includes this header;
/// formats/vtu_reader.cpp maps a cell's points to Bernstein dofs with it, formats/vtu_writer.cpp
/// places the points it writes.

#include <array>

namespace xiray {

/// VTK_HEXAHEDRON: 8 points, corners only.
constexpr int kVtkHexahedron = 12;
/// VTK_LAGRANGE_HEXAHEDRON: (p1+1)(p2+1)(p3+1) equispaced points.
constexpr int kVtkLagrangeHexahedron = 72;

/// Which VTK numbering of a Lagrange hexahedron's nodes.
enum class VtuNodeOrdering {
  Vtk8,  ///< VTU files older than version 2.2
  Vtk9,  ///< VTU version 2.2 and later
};

/// Position in the cell's point list of the node (i, j, k), 0 <= i <= order[0] etc., of a Lagrange
/// hexahedron (vtkHigherOrderHexahedron::PointIndexFromIJK; corners in VTK_HEXAHEDRON order).
int lagrangeHexPointIndex(int i, int j, int k, const std::array<int, 3>& order,
                          VtuNodeOrdering ordering);

}  // namespace xiray
