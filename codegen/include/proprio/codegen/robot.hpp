#pragma once
// The robot file (YAML, SI units): what one robot is. Every key is documented in
// docs/robot-file.md. Parsing validates everything it can without meshing; errors name the key.
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace proprio::codegen {

enum class ElementType { tet4, tet10 };

/// A set of mesh nodes, chosen geometrically or by a physical group of the mesh.
struct Region {
  enum class Kind {
    plane,  ///< nodes within `tolerance` of the plane (point, normal)
    box,    ///< nodes inside the axis-aligned box [min, max] (inclusive, with tolerance)
    band,   ///< boundary nodes whose coordinate along `axis` lies in [from, to] (a surface band)
    group,  ///< nodes of the named physical surface group of the mesh (e.g. a chamber cavity)
  };
  Kind kind = Kind::plane;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // plane
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); // plane (normalised on parse)
  Eigen::Vector3d min = Eigen::Vector3d::Zero();     // box
  Eigen::Vector3d max = Eigen::Vector3d::Zero();     // box
  int axis = 2;                                      // band: 0 = x, 1 = y, 2 = z
  double from = 0.0, to = 0.0;                       // band
  std::string group;                                 // group
  /// Geometric tolerance in metres; <= 0 means "automatic": 1e-6 of the mesh's bounding-box
  /// diagonal (resolved at selection time).
  double tolerance = 0.0;
};

/// PneuNet bending actuator (one segment). Documented in docs/robot-file.md with a sketch.
/// Axis along +z from the clamped base (z = 0) to the tip (z = length); the strain-limiting
/// base layer is on the -y side; chambers are cavities in the body above it.
/// Built as: a box [0, width] x [0, height] x [0, length] whose part above the base layer is cut
/// into R = chambers * ribs equal ribs along z by slots `gap` wide (the PneuNet's corrugation).
/// Rib j spans z in [j (l + gap), j (l + gap) + l], l = (length - (R - 1) gap) / R, and holds a
/// closed cavity [wall, width - wall] x [base_thickness, height - wall] x [z0_j + wall, z1_j - wall].
/// The ribs of one chamber are joined by channels (channel_width x channel_height, centred in x,
/// on top of the base layer) running under the slots between them; those slots stop `wall` above
/// the channel, the slots between chambers go down to the base layer. Chamber c's cavity (its ribs'
/// cavities and channels) is one closed surface, the physical surface group "chamber_c".
struct PneuNetParams {
  double length = 0.08;          ///< overall length along z
  double width = 0.016;          ///< along x
  double height = 0.014;         ///< along y, including the base layer
  double base_thickness = 0.004; ///< strain-limiting layer (solid) on the -y side
  double wall = 0.002;           ///< wall thickness around the cavities
  int chambers = 2;              ///< number of pressure chambers along z
  double gap = 0.002;            ///< slot between neighbouring ribs, along z
  int ribs = 3;                  ///< inflatable ribs per chamber, joined by channels
  double channel_width = 0.004;  ///< along x, of the channel joining a chamber's ribs
  double channel_height = 0.002; ///< along y, of that channel (it sits on the base layer)
};

/// Why these PneuNet parameters cannot be built ("" if they can): walls thicker than the body,
/// blocks too short for their cavities, ...
std::string pneunet_problem(const PneuNetParams& p);

/// The ranges of the robot file's numbers (docs/robot-file.md, "Limits"), one set of rules for the
/// parser, the STL check and the CLI. Outside them the linear FEM in double precision overflows,
/// locks or answers far from the physics without failing, so the parser refuses them by key.
namespace limits {
inline constexpr double length_min = 1e-4;        ///< m: smallest body dimension, wall, gap, mesh size
inline constexpr double length_max = 10.0;        ///< m: largest body extent (an STL in mm read as m is 1000x)
inline constexpr double youngs_min = 10.0;        ///< Pa: softer than any gel
inline constexpr double youngs_max = 1e12;        ///< Pa: stiffer than diamond
inline constexpr double poisson_min = -0.5;       ///< below, the elements stiffen (docs/robot-file.md, "Limits")
inline constexpr double poisson_max = 0.49;       ///< above, volumetric locking (no mixed formulation)
inline constexpr double density_min = 1.0;        ///< kg/m^3: lighter than air is not a solid
inline constexpr double density_max = 1e5;        ///< kg/m^3: denser than osmium
inline constexpr double rayleigh_mass_max = 1e4;  ///< 1/s
inline constexpr double rayleigh_stiffness_max = 1.0;  ///< s
inline constexpr double dt_max = 0.1;             ///< s: the PMI step; a sample rate of at least 10 Hz
inline constexpr int pneunet_cells_max = 64;      ///< chambers * ribs: the boolean cut grows with it
}  // namespace limits

struct Geometry {
  enum class Kind { cylinder, box, pneunet, stl, msh };
  Kind kind = Kind::cylinder;
  double length = 0.0;                             // cylinder: along +z from z = 0
  double radius = 0.0;                             // cylinder
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: [0, size] in each axis
  PneuNetParams pneunet;                           // pneunet
  std::filesystem::path path;                      // stl, msh: resolved against the robot file's folder
  double scale = 1.0;                              // stl: multiply coordinates (e.g. 1e-3 for mm)
};

struct MeshSpec {
  ElementType element = ElementType::tet10;
  double size = 0.0;  ///< target edge length (m), > 0
};

struct Material {
  double youngs_modulus = 0.0;  ///< E (Pa), > 0
  double poisson_ratio = 0.0;   ///< nu, in (-1, 0.5)
  double density = 0.0;         ///< rho (kg/m^3), > 0
  double rayleigh_mass = 0.0;       ///< alpha (1/s) in C = alpha M + beta K, >= 0
  double rayleigh_stiffness = 0.0;  ///< beta (s), >= 0
};

/// One contact case: an unknown 3D force on a group of surface nodes.
struct ContactSpec {
  std::string name;
  Region region;
};

/// One pressure chamber: the cavity surface on which its pressure acts.
struct ChamberSpec {
  std::string name;
  Region surface;  ///< usually Kind::group naming a physical surface group of the mesh
};

struct ImuSpec {
  std::string name;
  Eigen::Vector3d at = Eigen::Vector3d::Zero();  ///< site on (or near) the surface
};

struct SensorsSpec {
  std::vector<ImuSpec> imus;
  std::optional<int> place;  ///< ask for automatic placement of this many IMUs instead of fixed sites
};

struct SimulationSpec {
  double dt = 1e-3;  ///< PMI time step T (s), > 0
};

struct ReductionSpec {
  enum class Output { positions, sensors };
  double energy = 0.999;  ///< retained Hankel-value energy, in (0, 1]
  int max_order = 20;     ///< cap on r, >= 1
  Output output = Output::positions;
};

struct RobotSpec {
  std::string name;  ///< a C++ identifier (it names the generated namespace)
  Geometry geometry;
  MeshSpec mesh;
  Material material;
  std::vector<Region> fixed;  ///< union of these regions is clamped; must be non-empty
  std::vector<ContactSpec> contacts;  ///< `segments:` shorthand already expanded, in file order
  std::vector<ChamberSpec> actuation;
  SensorsSpec sensors;
  SimulationSpec simulation;
  ReductionSpec reduction;
  /// World gravity in the model's frame (m/s^2), `gravity:`. When given, the model carries the
  /// body load M g (FemModel::body_load) and the IMUs' gravity direction is this one; when not
  /// (the thesis's setting), no body load, and IMU synthesis takes gravity along -z.
  std::optional<Eigen::Vector3d> gravity;
  std::filesystem::path source;  ///< the robot file it was read from (empty when parsed from text)
};

/// Read and validate a robot file. Throws RobotFileError naming the file and key.
RobotSpec load_robot(const std::filesystem::path& file);

/// Parse YAML text; relative paths resolve against `base_dir`. Throws RobotFileError.
RobotSpec parse_robot(const std::string& yaml, const std::filesystem::path& base_dir = {});

}  // namespace proprio::codegen
