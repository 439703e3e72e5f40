#pragma once
// VTK XML UnstructuredGrid (.vtu, ASCII) and ParaView collection (.pvd) files: the mesh with
// point/cell fields, and time series of displacement snapshots that ParaView opens as an
// animation (File > Open the .pvd; "Warp By Vector" on "displacement" shows the motion).
//
// Cell types: tet4 -> VTK_TETRA (10), tet10 -> VTK_QUADRATIC_TETRA (24). VTK's quadratic tetra
// orders its nodes v0..v3, then the mid-edge nodes of (0,1) (1,2) (2,0) (0,3) (1,3) (2,3), which
// is our tet10 order (mesh.hpp) node for node; both orient v0..v3 positively.
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/mesh.hpp"

namespace proprio::codegen {

/// One data array: `values` has one row per component and one column per point (or cell).
struct VtuField {
  std::string name;
  Eigen::MatrixXd values;
};

/// VTK cell type of our element: 10 (VTK_TETRA) or 24 (VTK_QUADRATIC_TETRA).
int vtk_cell_type(ElementType element);

/// Position in VTK's node order of each of our element's nodes: vtk_node[i] = our node
/// vtk_node_order(element)[i]. (The identity for both elements; kept explicit so the mapping is
/// checked by a test rather than assumed.)
const std::vector<int>& vtk_node_order(ElementType element);

/// Write `mesh` with point fields (values.cols() == node count) and cell fields
/// (values.cols() == element count). Throws Error on a size mismatch, an empty or duplicate
/// field name, or a file that cannot be written.
void write_vtu(const std::filesystem::path& file, const Mesh& mesh,
               const std::vector<VtuField>& point_data = {},
               const std::vector<VtuField>& cell_data = {});

/// Node displacements (3 x node count) from a free-dof vector x (size model.n()); clamped
/// nodes are zero. Throws Error on a size mismatch.
Eigen::Matrix3Xd nodal_displacement(const FemModel& model, const Eigen::VectorXd& x);

/// Write the model's mesh with point data "displacement" from the free-dof vector x.
void write_vtu_displacement(const std::filesystem::path& file, const FemModel& model,
                            const Eigen::VectorXd& x);

/// One step of a time series: its time (s) and its .vtu file, relative to the .pvd's folder.
struct PvdEntry {
  double time = 0.0;
  std::filesystem::path file;
};

/// Write a ParaView collection file listing the entries as timesteps.
void write_pvd(const std::filesystem::path& file, const std::vector<PvdEntry>& entries);

}  // namespace proprio::codegen
