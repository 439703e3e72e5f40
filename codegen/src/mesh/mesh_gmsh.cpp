// Meshing through gmsh's C++ API: built-in geometries (OpenCASCADE kernel), STL import and .msh
// import, then conversion to our node ordering (mesh.hpp), orientation and boundary extraction.
#include <gmsh.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "io/number_text.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/printable.hpp"
#include "proprio/codegen/stl.hpp"

namespace proprio::codegen {
namespace {

// gmsh element type codes (gmsh manual, "MSH file format").
constexpr int kGmshTri3 = 2, kGmshTri6 = 9, kGmshTet4 = 4, kGmshTet10 = 11;

/// Our tet10 node k is gmsh's node kGmshToOurTet10[k]. gmsh orders the tet10 edge nodes
/// (0,1) (1,2) (2,0) (3,0) (3,2) (3,1) — checked against the coordinates of gmsh 4.8's output and
/// pinned by MeshTest.Tet10MidNodesAtEdgeMidpoints — ours are (0,1) (1,2) (0,2) (0,3) (1,3) (2,3).
constexpr std::array<int, 10> kGmshToOurTet10 = {0, 1, 2, 3, 4, 5, 6, 7, 9, 8};

std::string gmsh_message(const std::string& thrown) {
  std::string last;
  try {
    gmsh::logger::getLastError(last);
  } catch (...) {
  }
  return thrown.empty() ? last : thrown;
}

/// gmsh is one global state: serialise its users, initialise quietly and deterministically, and
/// always finalise (also when a step throws).
class GmshSession {
 public:
  explicit GmshSession(const std::string& model) : lock_(mutex()) {
    gmsh::initialize(0, nullptr, /*readConfigFiles=*/false);
    gmsh::option::setNumber("General.Terminal", 0);
    gmsh::option::setNumber("General.Verbosity", 1);
    // Determinism: one thread and a fixed seed, so the same input gives the same mesh bit for bit.
    gmsh::option::setNumber("General.NumThreads", 1);
    gmsh::option::setNumber("Mesh.MaxNumThreads1D", 1);
    gmsh::option::setNumber("Mesh.MaxNumThreads2D", 1);
    gmsh::option::setNumber("Mesh.MaxNumThreads3D", 1);
    gmsh::option::setNumber("Mesh.RandomSeed", 1);
    gmsh::model::add(model);
  }
  ~GmshSession() {
    try {
      gmsh::finalize();
    } catch (...) {
    }
  }
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
};

/// gmsh cannot be interrupted from outside a call and some inputs make it spin: while it works,
/// a watchdog thread ends the process with a message once `limit_s` has passed (exit status 1,
/// as for any error). Nothing of the run is written by then: outputs are written after meshing.
/// The message is formed here, before gmsh starts: the thread only writes it.
class GmshWatchdog {
 public:
  GmshWatchdog(const std::string& what, double limit_s)
      : message_("proprio: error: " + printable(what) + ": gmsh ran past the meshing time limit of " + detail::number_text(limit_s) +
                 " s (--mesh-time-limit; docs/robot-file.md, \"Limits\"); stopped\n"),
        thread_([this, limit_s] {
          std::unique_lock<std::mutex> lock(mutex_);
          if (done_cv_.wait_for(lock, std::chrono::duration<double>(limit_s), [this] { return done_; })) return;
          std::fputs(message_.c_str(), stderr);
          std::_Exit(1);
        }) {}
  ~GmshWatchdog() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    done_cv_.notify_one();
    thread_.join();
  }
  GmshWatchdog(const GmshWatchdog&) = delete;
  GmshWatchdog& operator=(const GmshWatchdog&) = delete;

 private:
  const std::string message_;
  std::mutex mutex_;
  std::condition_variable done_cv_;
  bool done_ = false;
  std::thread thread_;
};

void set_size(double size) {
  // Every OCC point gets the default size 1e22, so MeshSizeMax alone sets a uniform target size;
  // the minimum only stops gmsh from refining below a tenth of it around small features.
  gmsh::option::setNumber("Mesh.MeshSizeMax", size);
  gmsh::option::setNumber("Mesh.MeshSizeMin", 0.1 * size);
}

/// Refuse a size that would take gmsh minutes and gigabytes (a typo like 0.0004 for 0.004): the
/// body's bounding box filled with regular tets of edge `size` (volume size^3 / (6 sqrt 2)) is an
/// upper estimate of the element count.
void check_element_budget(double size, const std::string& what) {
  constexpr double kMaxElements = 3e6;
  double x0, y0, z0, x1, y1, z1;
  gmsh::model::getBoundingBox(-1, -1, x0, y0, z0, x1, y1, z1);
  const double estimate = (x1 - x0) * (y1 - y0) * (z1 - z0) / (size * size * size / (6.0 * std::sqrt(2.0)));
  if (estimate > kMaxElements) {
    std::ostringstream os;
    os.precision(3);
    os << what << ": mesh.size = " << size << " m would give up to about " << estimate
       << " tetrahedra (limit " << kMaxElements << "); use a larger size";
    throw MeshError(os.str());
  }
}

void generate(const RobotSpec& robot) {
  gmsh::model::mesh::generate(3);
  if (robot.mesh.element == ElementType::tet10) {
    // An STL is a faceted surface: bending mid-nodes onto its reparametrisation gains nothing
    // and can fold elements, so its tet10 mid-nodes stay at the edge midpoints.
    gmsh::option::setNumber("Mesh.SecondOrderLinear", robot.geometry.kind == Geometry::Kind::stl ? 1 : 0);
    gmsh::model::mesh::setOrder(2);
  }
}

// ---- geometries ---------------------------------------------------------------------------------

void build_pneunet(const PneuNetParams& p) {
  namespace occ = gmsh::model::occ;
  const std::string problem = pneunet_problem(p);
  if (!problem.empty()) throw MeshError("PneuNet geometry: " + problem);
  const double W = p.width, H = p.height, L = p.length, b = p.base_thickness, w = p.wall;
  const int R = p.chambers * p.ribs;
  const double rib = (L - (R - 1) * p.gap) / R;
  const auto z0 = [&](int j) { return j * (rib + p.gap); };  // start of rib j
  const int body = occ::addBox(0, 0, 0, W, H, L);
  // Slot tools reach past the body in x and y so that no tool face coincides with a body face.
  const double pad = std::max({W, H, L});
  const double channel_top = b + p.channel_height;
  gmsh::vectorpair tools;
  for (int j = 0; j + 1 < R; ++j) {
    const bool same_chamber = (j + 1) % p.ribs != 0;
    const double floor = same_chamber ? channel_top + w : b;
    tools.push_back({3, occ::addBox(-pad, floor, z0(j) + rib, W + 2 * pad, H - floor + pad, p.gap)});
  }
  for (int j = 0; j < R; ++j) tools.push_back({3, occ::addBox(w, b, z0(j) + w, W - 2 * w, H - w - b, rib - 2 * w)});
  for (int j = 0; j + 1 < R; ++j)
    if ((j + 1) % p.ribs != 0) {
      // From `wall` inside rib j's cavity to `wall` inside rib j+1's.
      const double from = z0(j) + rib - 2 * w, to = z0(j + 1) + 2 * w;
      tools.push_back({3, occ::addBox(0.5 * (W - p.channel_width), b, from, p.channel_width, p.channel_height, to - from)});
    }
  gmsh::vectorpair out;
  std::vector<gmsh::vectorpair> out_map;
  occ::cut({{3, body}}, tools, out, out_map);
  occ::synchronize();
  if (out.size() != 1 || out[0].first != 3)
    throw MeshError("PneuNet geometry: the boolean cut did not give one solid (got " +
                    std::to_string(out.size()) + " entities)");
  // Chamber c's cavity faces are the surfaces inside the box around its ribs' cavities; outer
  // faces never are (the slot faces span the full width, the rest is at least `wall` away).
  const double eps = 0.1 * std::min(w, p.gap);
  for (int c = 0; c < p.chambers; ++c) {
    const double from = z0(c * p.ribs) + w, to = z0((c + 1) * p.ribs - 1) + rib - w;
    gmsh::vectorpair faces;
    gmsh::model::getEntitiesInBoundingBox(w - eps, b - eps, from - eps, W - w + eps, H - w + eps, to + eps, faces, 2);
    std::vector<int> tags;
    for (const auto& f : faces) tags.push_back(f.second);
    std::sort(tags.begin(), tags.end());
    if (tags.size() < 6)
      throw MeshError("PneuNet geometry: chamber " + std::to_string(c) + " cavity has " +
                      std::to_string(tags.size()) + " faces, expected at least 6");
    const int group = gmsh::model::addPhysicalGroup(2, tags);
    gmsh::model::setPhysicalName(2, group, "chamber_" + std::to_string(c));
  }
}

/// Surface triangles of the merged STL, as vertex-tag triples.
std::vector<std::array<std::size_t, 3>> stl_triangles() {
  std::vector<std::array<std::size_t, 3>> tris;
  std::vector<int> types;
  std::vector<std::vector<std::size_t>> etags, ntags;
  gmsh::model::mesh::getElements(types, etags, ntags, 2);
  for (std::size_t t = 0; t < types.size(); ++t) {
    if (types[t] != kGmshTri3) continue;
    for (std::size_t i = 0; i + 2 < ntags[t].size(); i += 3)
      tris.push_back({ntags[t][i], ntags[t][i + 1], ntags[t][i + 2]});
  }
  return tris;
}

void build_stl(const Geometry& g) {
  const std::string name = g.path.string();
  if (!std::filesystem::is_regular_file(g.path)) throw MeshError("STL file '" + name + "' does not exist");
  // gmsh spins without end on some bad surfaces (a NaN corner, a zero-area triangle): check first.
  check_stl_surface(read_stl(g.path), g.scale, name);
  try {
    gmsh::merge(name);
  } catch (const std::string& e) {
    throw MeshError("cannot read STL file '" + name + "': " + gmsh_message(e));
  }
  // STL stores each triangle with its own corners; merge coincident ones so that the surface is
  // one connected triangulation for the classification below.
  gmsh::model::mesh::removeDuplicateNodes();
  if (stl_triangles().empty()) throw MeshError("cannot read STL file '" + name + "': gmsh finds no triangles in it");

  if (g.scale != 1.0) {
    std::vector<std::size_t> tags;
    std::vector<double> coords, pc;
    gmsh::model::mesh::getNodes(tags, coords, pc);
    for (std::size_t i = 0; i < tags.size(); ++i)
      gmsh::model::mesh::setNode(tags[i], {g.scale * coords[3 * i], g.scale * coords[3 * i + 1],
                                           g.scale * coords[3 * i + 2]},
                                 {});
  }
  // Split the triangulation into smooth patches (40 degree feature angle), give each a
  // parametrization so it can be remeshed at the requested size, and close the volume.
  gmsh::model::mesh::classifySurfaces(40.0 * M_PI / 180.0, true, true, M_PI);
  gmsh::model::mesh::createGeometry();
  gmsh::vectorpair surfaces;
  gmsh::model::getEntities(surfaces, 2);
  std::vector<int> tags;
  for (const auto& s : surfaces) tags.push_back(s.second);
  const int loop = gmsh::model::geo::addSurfaceLoop(tags);
  gmsh::model::geo::addVolume({loop});
  gmsh::model::geo::synchronize();
}

/// A .msh file's nodes are used as they are: refuse one that is not finite, and an extent outside
/// the robot file's limits (a file in millimetres), naming the file and the node's coordinates
/// (gmsh's node numbers are not kept).
void check_msh_nodes(const Mesh& mesh, const std::string& name) {
  for (int n = 0; n < mesh.node_count(); ++n)
    if (!mesh.nodes.col(n).allFinite()) {
      std::ostringstream os;
      os << "mesh file '" << name << "': the node at (" << mesh.nodes(0, n) << ", "
         << mesh.nodes(1, n) << ", " << mesh.nodes(2, n) << ") is not finite: every coordinate must be a finite number";
      throw MeshError(os.str());
    }
  const double extent = (mesh.nodes.rowwise().maxCoeff() - mesh.nodes.rowwise().minCoeff()).maxCoeff();
  if (!(extent >= limits::length_min && extent <= limits::length_max)) {
    std::ostringstream os;
    os << "mesh file '" << name << "' spans " << extent << " m (the largest side of its bounding box); a body must span between "
       << limits::length_min << " and " << limits::length_max << " m (docs/robot-file.md, \"Limits\"); .msh coordinates are metres";
    throw MeshError(os.str());
  }
}

void build_msh(const Geometry& g) {
  const std::string name = g.path.string();
  if (!std::filesystem::is_regular_file(g.path)) throw MeshError("mesh file '" + name + "' does not exist");
  try {
    gmsh::open(name);
  } catch (const std::string& e) {
    throw MeshError("cannot read mesh file '" + name + "': " + gmsh_message(e));
  }
  std::vector<int> types;
  std::vector<std::vector<std::size_t>> etags, ntags;
  gmsh::model::mesh::getElements(types, etags, ntags, 3);
  if (types.empty())
    throw MeshError("mesh file '" + name + "' holds no tetrahedra (no 3D elements to build a model on)");
}

// ---- conversion to our Mesh -----------------------------------------------------------------------

/// On a coarse mesh of a curved body, gmsh's geometry-following mid-nodes can fold a tet10 (its
/// Jacobian changes sign inside although its vertices are positive). Move the mid-nodes of each
/// folded element back to its straight edge midpoints — a straight tet10 is as valid as its tet4 —
/// and repeat, since this bends the neighbours sharing those edges a little. Deterministic.
void straighten_folded(Mesh& mesh) {
  for (int pass = 0; pass < 8; ++pass) {
    int folded = 0;
    for (int e = 0; e < mesh.element_count(); ++e) {
      if (element_min_jacobian(mesh, e) > 0.0) continue;
      ++folded;
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b)
          mesh.nodes.col(mesh.elements(tet10_edge_node(a, b), e)) =
              0.5 * (mesh.nodes.col(mesh.elements(a, e)) + mesh.nodes.col(mesh.elements(b, e)));
    }
    if (folded == 0) return;
  }
}

/// Read gmsh's current 3D mesh into ours: our tet10 ordering, positive orientation, contiguous
/// numbering of the nodes the elements use (in order of first use), outward boundary, and the
/// physical surface groups mapped onto boundary faces.
Mesh extract(ElementType element, const std::string& what) {
  Mesh mesh;
  mesh.element = element;
  const int npe = element == ElementType::tet4 ? 4 : 10;
  const int want = element == ElementType::tet4 ? kGmshTet4 : kGmshTet10;

  std::vector<int> types;
  std::vector<std::vector<std::size_t>> etags, ntags;
  gmsh::model::mesh::getElements(types, etags, ntags, 3);
  std::vector<std::pair<std::size_t, const std::size_t*>> elems;  // (gmsh tag, its nodes)
  for (std::size_t t = 0; t < types.size(); ++t) {
    if (types[t] != want) {
      std::string tname;
      int dim = 0, order = 0, nn = 0, nprim = 0;
      std::vector<double> lc;
      gmsh::model::mesh::getElementProperties(types[t], tname, dim, order, nn, lc, nprim);
      throw MeshError(what + ": has " + std::to_string(etags[t].size()) + " element(s) of type '" + tname +
                      "'; only " + (npe == 4 ? "4" : "10") + "-node tetrahedra are supported here");
    }
    for (std::size_t i = 0; i < etags[t].size(); ++i) elems.emplace_back(etags[t][i], &ntags[t][npe * i]);
  }
  if (elems.empty()) throw MeshError(what + ": has no tetrahedra (no 3D elements to build a model on)");
  std::sort(elems.begin(), elems.end(), [](const auto& a, const auto& b) { return a.first < b.first; });

  std::vector<std::size_t> node_tags;
  std::vector<double> coords, pc;
  gmsh::model::mesh::getNodes(node_tags, coords, pc);
  std::unordered_map<std::size_t, std::size_t> pos;  // gmsh node tag -> position in coords
  pos.reserve(node_tags.size());
  for (std::size_t i = 0; i < node_tags.size(); ++i) pos.emplace(node_tags[i], i);

  std::unordered_map<std::size_t, int> ours;  // gmsh node tag -> our index
  std::vector<std::size_t> order;             // our index -> position in coords
  mesh.elements.resize(npe, static_cast<Eigen::Index>(elems.size()));
  for (std::size_t e = 0; e < elems.size(); ++e)
    for (int k = 0; k < npe; ++k) {
      const std::size_t tag = elems[e].second[npe == 10 ? kGmshToOurTet10[k] : k];
      auto [it, inserted] = ours.emplace(tag, static_cast<int>(order.size()));
      if (inserted) {
        const auto p = pos.find(tag);
        if (p == pos.end()) throw MeshError(what + ": element references a node gmsh does not list");
        order.push_back(p->second);
      }
      mesh.elements(k, static_cast<Eigen::Index>(e)) = it->second;
    }
  mesh.nodes.resize(3, static_cast<Eigen::Index>(order.size()));
  for (std::size_t i = 0; i < order.size(); ++i)
    for (int c = 0; c < 3; ++c) mesh.nodes(c, static_cast<Eigen::Index>(i)) = coords[3 * order[i] + c];

  // Positive orientation: swap vertices 1 and 2 (and with them the mid-nodes (0,1)<->(0,2) and
  // (1,3)<->(2,3)); gmsh usually delivers positive tets already, imported files may not.
  for (int e = 0; e < mesh.element_count(); ++e)
    if (element_volume(mesh, e) < 0.0) {
      std::swap(mesh.elements(1, e), mesh.elements(2, e));
      if (npe == 10) {
        std::swap(mesh.elements(4, e), mesh.elements(6, e));
        std::swap(mesh.elements(8, e), mesh.elements(9, e));
      }
    }
  if (npe == 10) straighten_folded(mesh);
  compute_boundary(mesh);

  // Physical surface groups -> boundary faces, matched by their sorted vertex triple.
  std::map<std::array<int, 3>, int> face_of;
  for (int f = 0; f < mesh.boundary.cols(); ++f) {
    std::array<int, 3> key = {mesh.boundary(0, f), mesh.boundary(1, f), mesh.boundary(2, f)};
    std::sort(key.begin(), key.end());
    face_of.emplace(key, f);
  }
  gmsh::vectorpair groups;
  gmsh::model::getPhysicalGroups(groups, 2);
  for (const auto& [dim, gtag] : groups) {
    std::string gname;
    gmsh::model::getPhysicalName(dim, gtag, gname);
    if (gname.empty()) gname = "surface_" + std::to_string(gtag);
    std::vector<int> entities;
    gmsh::model::getEntitiesForPhysicalGroup(dim, gtag, entities);
    std::vector<int> faces;
    for (int ent : entities) {
      std::vector<int> ftypes;
      std::vector<std::vector<std::size_t>> fetags, fntags;
      gmsh::model::mesh::getElements(ftypes, fetags, fntags, 2, ent);
      for (std::size_t t = 0; t < ftypes.size(); ++t) {
        const std::size_t nn = ftypes[t] == kGmshTri6 ? 6 : ftypes[t] == kGmshTri3 ? 3 : 0;
        if (nn == 0) continue;
        for (std::size_t i = 0; i + nn <= fntags[t].size(); i += nn) {
          std::array<int, 3> key{};
          bool known = true;
          for (int k = 0; k < 3; ++k) {
            const auto it = ours.find(fntags[t][i + k]);
            if (it == ours.end()) known = false;
            else key[k] = it->second;
          }
          if (!known) continue;
          std::sort(key.begin(), key.end());
          // Faces inside the volume (an interface) are not boundary faces: they carry no load here.
          const auto f = face_of.find(key);
          if (f != face_of.end()) faces.push_back(f->second);
        }
      }
    }
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    if (!faces.empty()) mesh.surface_groups[gname] = std::move(faces);
  }
  return mesh;
}

}  // namespace

Mesh make_mesh(const RobotSpec& robot, const MeshOptions& options) {
  const Geometry& g = robot.geometry;
  const std::string what = robot.name.empty() ? std::string("mesh") : "mesh of '" + robot.name + "'";
  if (g.kind != Geometry::Kind::msh && !(robot.mesh.size > 0.0))
    throw MeshError(what + ": mesh.size must be > 0");
  if (!(options.time_limit_s > 0.0) || !std::isfinite(options.time_limit_s))
    throw MeshError(what + ": the meshing time limit (--mesh-time-limit) must be a finite number of seconds > 0, got " +
                    detail::number_text(options.time_limit_s));
  Mesh mesh;
  try {
    GmshSession session(robot.name.empty() ? "robot" : robot.name);
    const GmshWatchdog watchdog(what, options.time_limit_s);
    try {
      namespace occ = gmsh::model::occ;
      switch (g.kind) {
        case Geometry::Kind::cylinder:
          if (!(g.length > 0.0 && g.radius > 0.0)) throw MeshError(what + ": cylinder needs length > 0 and radius > 0");
          occ::addCylinder(0, 0, 0, 0, 0, g.length, g.radius);
          occ::synchronize();
          break;
        case Geometry::Kind::box:
          if ((g.size.array() <= 0.0).any()) throw MeshError(what + ": box size must be > 0 in every axis");
          occ::addBox(0, 0, 0, g.size.x(), g.size.y(), g.size.z());
          occ::synchronize();
          break;
        case Geometry::Kind::pneunet: build_pneunet(g.pneunet); break;
        case Geometry::Kind::stl: build_stl(g); break;
        case Geometry::Kind::msh: build_msh(g); break;
      }
      if (g.kind == Geometry::Kind::msh) {
        // The file's own mesh; raise or lower its order to the requested element.
        gmsh::model::mesh::setOrder(robot.mesh.element == ElementType::tet10 ? 2 : 1);
      } else {
        check_element_budget(robot.mesh.size, what);
        set_size(robot.mesh.size);
        generate(robot);
      }
      mesh = extract(robot.mesh.element, what);
      if (g.kind == Geometry::Kind::msh) check_msh_nodes(mesh, g.path.string());
    } catch (const std::string& e) {
      // gmsh's API reports errors by throwing its message; read it while gmsh still runs.
      throw MeshError(what + ": gmsh failed: " + gmsh_message(e));
    }
  } catch (const Error&) {
    throw;
  } catch (const std::string& e) {  // from gmsh's initialisation
    throw MeshError(what + ": gmsh failed: " + e);
  } catch (const std::bad_alloc&) {
    throw MeshError(what + ": out of memory while meshing (mesh.size " + std::to_string(robot.mesh.size) + " m)");
  } catch (const std::exception& e) {
    throw MeshError(what + ": meshing failed: " + e.what());
  } catch (...) {
    throw MeshError(what + ": gmsh failed with an unknown error");
  }
  validate_mesh(mesh);
  return mesh;
}

}  // namespace proprio::codegen
