// VTK XML UnstructuredGrid (.vtu) and collection (.pvd) writers (see vtu.hpp).
#include "proprio/codegen/vtu.hpp"

#include <fstream>
#include <set>

#include "number_text.hpp"
#include "proprio/codegen/error.hpp"

namespace proprio::codegen {

namespace {

constexpr int kVtkTetra = 10;
constexpr int kVtkQuadraticTetra = 24;

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

void write_text(const std::filesystem::path& file, const std::string& text, const char* what) {
  std::ofstream out(file, std::ios::binary);
  if (!out) throw Error(std::string(what) + ": cannot open " + file.string() + " for writing");
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out) throw Error(std::string(what) + ": writing " + file.string() + " failed");
}

/// Appends one Float64 DataArray, `values` column by column (tuple by tuple), 3 tuples... per line.
void append_float_array(std::string& text, const std::string& name, const Eigen::MatrixXd& values) {
  text += "        <DataArray type=\"Float64\"";
  if (!name.empty()) text += " Name=\"" + xml_escape(name) + "\"";
  text += " NumberOfComponents=\"" + std::to_string(values.rows()) + "\" format=\"ascii\">\n";
  for (Eigen::Index j = 0; j < values.cols(); ++j) {
    text += "          ";
    for (Eigen::Index i = 0; i < values.rows(); ++i) {
      if (i) text += ' ';
      detail::append_number(text, values(i, j));
    }
    text += '\n';
  }
  text += "        </DataArray>\n";
}

void append_fields(std::string& text, const char* section, const std::vector<VtuField>& fields,
                   Eigen::Index count, const char* what) {
  std::set<std::string> names;
  for (const VtuField& f : fields) {
    if (f.name.empty()) throw Error(std::string("VTU: a ") + what + " field has no name");
    if (!names.insert(f.name).second)
      throw Error(std::string("VTU: two ") + what + " fields are named '" + f.name + "'");
    if (f.values.cols() != count || f.values.rows() < 1)
      throw Error(std::string("VTU: ") + what + " field '" + f.name + "' has " +
                  std::to_string(f.values.rows()) + " x " + std::to_string(f.values.cols()) +
                  " values, expected components x " + std::to_string(count));
  }
  if (fields.empty()) return;
  text += std::string("      <") + section;
  // Name the first 3-component field as the active vectors so ParaView's Warp By Vector picks it.
  for (const VtuField& f : fields)
    if (f.values.rows() == 3) {
      text += " Vectors=\"" + xml_escape(f.name) + "\"";
      break;
    }
  text += ">\n";
  for (const VtuField& f : fields) append_float_array(text, f.name, f.values);
  text += std::string("      </") + section + ">\n";
}

}  // namespace

int vtk_cell_type(ElementType element) {
  return element == ElementType::tet4 ? kVtkTetra : kVtkQuadraticTetra;
}

const std::vector<int>& vtk_node_order(ElementType element) {
  // VTK_TETRA: v0..v3 with (v1-v0) x (v2-v0) . (v3-v0) > 0, as ours.
  static const std::vector<int> tet4{0, 1, 2, 3};
  // VTK_QUADRATIC_TETRA: v0..v3, then mid-edge nodes of (0,1) (1,2) (2,0) (0,3) (1,3) (2,3);
  // ours (mesh.hpp): 4:(0,1) 5:(1,2) 6:(0,2) 7:(0,3) 8:(1,3) 9:(2,3): the same edges in the same
  // order, so position i of VTK's list is our node i.
  static const std::vector<int> tet10{0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  return element == ElementType::tet4 ? tet4 : tet10;
}

void write_vtu(const std::filesystem::path& file, const Mesh& mesh,
               const std::vector<VtuField>& point_data, const std::vector<VtuField>& cell_data) {
  const Eigen::Index nodes = mesh.node_count(), cells = mesh.element_count();
  const int per_element = mesh.nodes_per_element();
  if (mesh.elements.rows() != per_element)
    throw Error("VTU: the mesh's elements have " + std::to_string(mesh.elements.rows()) +
                " rows, a " + (mesh.element == ElementType::tet4 ? "tet4" : "tet10") +
                " mesh needs " + std::to_string(per_element));
  const std::vector<int>& order = vtk_node_order(mesh.element);

  std::string text;
  text.reserve(static_cast<std::size_t>(nodes) * 80 * (1 + point_data.size()) +
               static_cast<std::size_t>(cells) * 80);
  text += "<?xml version=\"1.0\"?>\n";
  text += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
          "header_type=\"UInt64\">\n";
  text += "  <UnstructuredGrid>\n";
  text += "    <Piece NumberOfPoints=\"" + std::to_string(nodes) + "\" NumberOfCells=\"" +
          std::to_string(cells) + "\">\n";
  append_fields(text, "PointData", point_data, nodes, "point");
  append_fields(text, "CellData", cell_data, cells, "cell");
  text += "      <Points>\n";
  append_float_array(text, "", mesh.nodes);
  text += "      </Points>\n";
  text += "      <Cells>\n";
  text += "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (Eigen::Index e = 0; e < cells; ++e) {
    text += "          ";
    for (int a = 0; a < per_element; ++a) {
      const int node = mesh.elements(order[static_cast<std::size_t>(a)], e);
      if (node < 0 || node >= nodes)
        throw Error("VTU: element " + std::to_string(e) + " refers to node " +
                    std::to_string(node) + ", the mesh has " + std::to_string(nodes));
      if (a) text += ' ';
      detail::append_number(text, node);
    }
    text += '\n';
  }
  text += "        </DataArray>\n";
  text += "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (Eigen::Index e = 0; e < cells; ++e) {
    text += (e % 16 == 0) ? "          " : " ";
    detail::append_number(text, static_cast<long long>((e + 1) * per_element));
    if (e % 16 == 15 || e + 1 == cells) text += '\n';
  }
  text += "        </DataArray>\n";
  text += "        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  const std::string type = std::to_string(vtk_cell_type(mesh.element));
  for (Eigen::Index e = 0; e < cells; ++e) {
    text += (e % 16 == 0) ? "          " : " ";
    text += type;
    if (e % 16 == 15 || e + 1 == cells) text += '\n';
  }
  text += "        </DataArray>\n";
  text += "      </Cells>\n";
  text += "    </Piece>\n";
  text += "  </UnstructuredGrid>\n";
  text += "</VTKFile>\n";
  write_text(file, text, "VTU");
}

Eigen::Matrix3Xd nodal_displacement(const FemModel& model, const Eigen::VectorXd& x) {
  if (x.size() != model.n())
    throw Error("displacement vector has " + std::to_string(x.size()) + " entries, the model has " +
                std::to_string(model.n()) + " free dofs");
  Eigen::Matrix3Xd u = Eigen::Matrix3Xd::Zero(3, model.mesh.node_count());
  for (int i = 0; i < model.n(); ++i) {
    const int g = model.global_of_free[static_cast<std::size_t>(i)];
    if (g < 0 || g >= 3 * model.mesh.node_count())
      throw Error("model: free dof " + std::to_string(i) + " maps to global dof " +
                  std::to_string(g) + ", outside the mesh's " +
                  std::to_string(3 * model.mesh.node_count()));
    u(g % 3, g / 3) = x(i);
  }
  return u;
}

void write_vtu_displacement(const std::filesystem::path& file, const FemModel& model,
                            const Eigen::VectorXd& x) {
  write_vtu(file, model.mesh, {VtuField{"displacement", nodal_displacement(model, x)}});
}

void write_pvd(const std::filesystem::path& file, const std::vector<PvdEntry>& entries) {
  std::string text = "<?xml version=\"1.0\"?>\n";
  text += "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n";
  text += "  <Collection>\n";
  for (const PvdEntry& entry : entries) {
    text += "    <DataSet timestep=\"";
    detail::append_number(text, entry.time);
    text += "\" group=\"\" part=\"0\" file=\"" + xml_escape(entry.file.generic_string()) + "\"/>\n";
  }
  text += "  </Collection>\n";
  text += "</VTKFile>\n";
  write_text(file, text, "PVD");
}

}  // namespace proprio::codegen
