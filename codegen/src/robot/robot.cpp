// Robot file parsing (YAML, SI units). Every key is documented in docs/robot-file.md; this file
// is the schema. Each error names the file, the key path and, where yaml-cpp knows it, the line.
#include "proprio/codegen/robot.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/names.hpp"

namespace proprio::codegen {
namespace {

/// A YAML node together with where it sits in the file, so every error can say where.
class Ctx {
 public:
  Ctx(YAML::Node node, std::string path, const std::string* file)
      : node_(std::move(node)), path_(std::move(path)), file_(file) {}

  const YAML::Node& node() const { return node_; }
  const std::string& path() const { return path_; }

  /// "'material.rayleigh'" or "top level".
  std::string where() const { return path_.empty() ? "top level" : "'" + path_ + "'"; }

  [[noreturn]] void fail(const std::string& what) const {
    std::ostringstream os;
    os << *file_ << ": " << what;
    if (node_.IsDefined() && node_.Mark().line >= 0) os << " (line " << node_.Mark().line + 1 << ")";
    throw RobotFileError(os.str());
  }

  Ctx child(const std::string& key) const {
    return Ctx(node_[key], path_.empty() ? key : path_ + "." + key, file_);
  }
  Ctx item(std::size_t i) const { return Ctx(node_[i], path_ + "[" + std::to_string(i) + "]", file_); }

  bool has(const std::string& key) const { return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull(); }

  void expect_map() const {
    if (!node_.IsMap()) fail(where() + " must be a mapping (key: value)");
  }
  void expect_sequence() const {
    if (!node_.IsSequence()) fail(where() + " must be a list");
  }

  /// Reject any key not in `allowed`: a typo must not be silently ignored.
  void only_keys(std::initializer_list<const char*> allowed) const {
    expect_map();
    std::set<std::string> seen;
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) Ctx(kv.first, path_, file_).fail("a key " + (path_.empty() ? std::string("at top level") : "in '" + path_ + "'") + " must be a plain name, not a list or mapping");
      const auto key = kv.first.Scalar();
      // yaml-cpp keeps both entries of a repeated key and lookups see only the first: refuse it.
      if (!seen.insert(key).second)
        Ctx(kv.first, path_, file_).fail("duplicate key '" + key + "' " + (path_.empty() ? "at top level" : "in '" + path_ + "'"));
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        Ctx(kv.first, path_, file_)
            .fail("unknown key '" + key + "' " + (path_.empty() ? "at top level" : "in '" + path_ + "'") +
                  " (allowed: " + list + ")");
      }
    }
  }

  Ctx required(const std::string& key) const {
    expect_map();
    if (!has(key))
      fail("missing required key '" + key + "' " + (path_.empty() ? "at top level" : "in '" + path_ + "'"));
    return child(key);
  }

  double as_double() const {
    if (!node_.IsScalar()) fail(where() + " must be a number");
    try {
      const double v = node_.as<double>();
      if (!std::isfinite(v)) fail(where() + " must be a finite number");
      return v;
    } catch (const YAML::BadConversion&) {
      // A number beyond double's range (1e999) is a number still: say what is wrong with it.
      char* end = nullptr;
      const std::string& text = node_.Scalar();
      const bool numeric = !text.empty() && (std::strtod(text.c_str(), &end), end == text.c_str() + text.size());
      fail(where() + (numeric ? " must be a finite number" : " must be a number") + ", got '" + text + "'");
    }
  }
  int as_int() const {
    if (!node_.IsScalar()) fail(where() + " must be an integer");
    try {
      return node_.as<int>();
    } catch (const YAML::BadConversion&) {
      fail(where() + " must be an integer, got '" + node_.Scalar() + "'");
    }
  }
  std::string as_string() const {
    if (!node_.IsScalar()) fail(where() + " must be a string");
    return node_.Scalar();
  }
  Eigen::Vector3d as_vec3() const {
    if (!node_.IsSequence() || node_.size() != 3) fail(where() + " must be a list of 3 numbers [x, y, z]");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = item(static_cast<std::size_t>(i)).as_double();
    return v;
  }

  double positive() const {
    const double v = as_double();
    if (!(v > 0.0)) fail(where() + " must be > 0, got " + node_.Scalar());
    return v;
  }
  double non_negative() const {
    const double v = as_double();
    if (!(v >= 0.0)) fail(where() + " must be >= 0, got " + node_.Scalar());
    return v;
  }
  /// A number in [lo, hi] (the limits of robot.hpp); `why` says what goes wrong outside.
  double within(double lo, double hi, const char* unit, const std::string& why) const {
    const double v = as_double();
    if (!(v >= lo && v <= hi)) {
      std::ostringstream os;
      os << where() << " = " << node_.Scalar() << " is outside [" << lo << ", " << hi << "]" << unit << ": " << why
         << " (docs/robot-file.md, \"Limits\")";
      fail(os.str());
    }
    return v;
  }
  /// A body dimension in metres (limits::length_min .. length_max).
  double length() const {
    return within(limits::length_min, limits::length_max, " m",
                  "a body dimension must be between 0.1 mm and 10 m (is the file in millimetres?)");
  }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string* file_;
};

int parse_axis(const Ctx& c) {
  const std::string a = c.as_string();
  if (a == "x" || a == "0") return 0;
  if (a == "y" || a == "1") return 1;
  if (a == "z" || a == "2") return 2;
  c.fail(c.where() + " must be x, y or z, got '" + a + "'");
}

void parse_tolerance(const Ctx& c, Region& r) {
  if (c.has("tolerance")) r.tolerance = c.child("tolerance").non_negative();
}

/// A region: exactly one of plane / box / band / group, plus an optional tolerance. A plain
/// string is shorthand for {group: NAME} (useful for chamber surfaces).
Region parse_region(const Ctx& c) {
  Region r;
  if (c.node().IsScalar()) {
    r.kind = Region::Kind::group;
    r.group = c.as_string();
    return r;
  }
  c.only_keys({"plane", "box", "band", "group", "tolerance"});
  int kinds = 0;
  for (const char* k : {"plane", "box", "band", "group"}) kinds += c.has(k) ? 1 : 0;
  if (kinds != 1)
    c.fail(c.where() + " must have exactly one of 'plane', 'box', 'band' or 'group'");
  if (c.has("plane")) {
    const Ctx p = c.child("plane");
    p.only_keys({"point", "normal"});
    r.kind = Region::Kind::plane;
    r.point = p.required("point").as_vec3();
    r.normal = p.required("normal").as_vec3();
    if (!(r.normal.norm() > 0.0)) p.child("normal").fail(p.child("normal").where() + " must be non-zero");
    r.normal.normalize();
  } else if (c.has("box")) {
    const Ctx b = c.child("box");
    b.only_keys({"min", "max"});
    r.kind = Region::Kind::box;
    r.min = b.required("min").as_vec3();
    r.max = b.required("max").as_vec3();
    if ((r.max.array() < r.min.array()).any()) b.fail(b.where() + ": 'max' must be >= 'min' in every axis");
  } else if (c.has("band")) {
    const Ctx b = c.child("band");
    b.only_keys({"axis", "from", "to"});
    r.kind = Region::Kind::band;
    r.axis = parse_axis(b.required("axis"));
    r.from = b.required("from").as_double();
    r.to = b.required("to").as_double();
    if (!(r.to > r.from)) b.fail(b.where() + ": 'to' must be > 'from'");
  } else {
    r.kind = Region::Kind::group;
    r.group = c.child("group").as_string();
    if (r.group.empty()) c.child("group").fail(c.child("group").where() + " must be a non-empty name");
  }
  parse_tolerance(c, r);
  return r;
}

void parse_geometry(const Ctx& g, const std::filesystem::path& base_dir, Geometry& geo) {
  g.expect_map();
  const std::string kind = g.required("kind").as_string();
  if (kind == "cylinder") {
    g.only_keys({"kind", "length", "radius"});
    geo.kind = Geometry::Kind::cylinder;
    geo.length = g.required("length").length();
    geo.radius = g.required("radius").length();
  } else if (kind == "box") {
    g.only_keys({"kind", "size"});
    geo.kind = Geometry::Kind::box;
    const Ctx s = g.required("size");
    for (int i = 0; i < 3; ++i) {
      if (!s.node().IsSequence() || s.node().size() != 3) s.fail(s.where() + " must be a list of 3 numbers [x, y, z]");
      geo.size[i] = s.item(static_cast<std::size_t>(i)).length();
    }
  } else if (kind == "pneunet") {
    g.only_keys({"kind", "length", "width", "height", "base_thickness", "wall", "gap", "chambers", "ribs",
                 "channel_width", "channel_height"});
    geo.kind = Geometry::Kind::pneunet;
    PneuNetParams& p = geo.pneunet;
    if (g.has("length")) p.length = g.child("length").length();
    if (g.has("width")) p.width = g.child("width").length();
    if (g.has("height")) p.height = g.child("height").length();
    if (g.has("base_thickness")) p.base_thickness = g.child("base_thickness").length();
    if (g.has("wall")) p.wall = g.child("wall").length();
    if (g.has("gap")) p.gap = g.child("gap").length();
    if (g.has("channel_width")) p.channel_width = g.child("channel_width").length();
    if (g.has("channel_height")) p.channel_height = g.child("channel_height").length();
    if (g.has("chambers")) {
      p.chambers = g.child("chambers").as_int();
      if (p.chambers < 1) g.child("chambers").fail("'geometry.chambers' must be >= 1");
    }
    if (g.has("ribs")) {
      p.ribs = g.child("ribs").as_int();
      if (p.ribs < 1) g.child("ribs").fail("'geometry.ribs' must be >= 1");
    }
    if (p.chambers * static_cast<long>(p.ribs) > limits::pneunet_cells_max)
      g.fail("'geometry.chambers' * 'geometry.ribs' = " + std::to_string(p.chambers * static_cast<long>(p.ribs)) +
             " is more than " + std::to_string(limits::pneunet_cells_max) +
             " ribs in all: gmsh's boolean cut of that many cavities takes too long (docs/robot-file.md, \"Limits\")");
    const std::string problem = pneunet_problem(p);
    if (!problem.empty()) g.fail("inconsistent PneuNet geometry in 'geometry': " + problem);
  } else if (kind == "stl" || kind == "msh") {
    if (kind == "stl") {
      g.only_keys({"kind", "path", "scale"});
      geo.kind = Geometry::Kind::stl;
      if (g.has("scale")) geo.scale = g.child("scale").within(1e-6, 1e6, "", "a unit conversion factor (0.001 for millimetres)");
    } else {
      g.only_keys({"kind", "path"});
      geo.kind = Geometry::Kind::msh;
    }
    std::filesystem::path path = g.required("path").as_string();
    geo.path = path.is_relative() && !base_dir.empty() ? base_dir / path : path;
  } else {
    g.child("kind").fail("'geometry.kind' must be one of cylinder, box, pneunet, stl, msh; got '" + kind + "'");
  }
}

/// `segments: {axis, from, to, count, prefix}` -> `count` contacts prefix0..prefix{count-1},
/// contact i a surface band [from + i w, from + (i+1) w] with w = (to - from) / count.
void expand_segments(const Ctx& s, std::vector<ContactSpec>& out) {
  s.only_keys({"axis", "from", "to", "count", "prefix", "tolerance"});
  const int axis = parse_axis(s.required("axis"));
  const double from = s.required("from").as_double();
  const double to = s.required("to").as_double();
  if (!(to > from)) s.fail(s.where() + ": 'to' must be > 'from'");
  const int count = s.required("count").as_int();
  if (count < 1) s.child("count").fail(s.child("count").where() + " must be >= 1");
  const std::string prefix = s.has("prefix") ? s.child("prefix").as_string() : std::string("seg");
  if (const std::string why = identifier_problem(prefix + "0"); !why.empty())
    s.child("prefix").fail(s.child("prefix").where() + " = '" + prefix + "' must start a C++ identifier: " + why +
                           " (docs/robot-file.md, \"Names\")");
  const double w = (to - from) / count;
  for (int i = 0; i < count; ++i) {
    ContactSpec c;
    c.name = prefix + std::to_string(i);
    c.region.kind = Region::Kind::band;
    c.region.axis = axis;
    c.region.from = from + i * w;
    c.region.to = i + 1 == count ? to : from + (i + 1) * w;
    parse_tolerance(s, c.region);
    out.push_back(std::move(c));
  }
}

RobotSpec parse(const YAML::Node& root_node, const std::filesystem::path& base_dir, const std::string& label) {
  const Ctx root(root_node, "", &label);
  if (!root_node.IsMap()) root.fail("a robot file must be a YAML mapping at top level");
  root.only_keys({"name", "geometry", "mesh", "material", "fixed", "contacts", "actuation", "sensors",
                  "simulation", "reduction", "gravity"});
  RobotSpec r;

  const Ctx name = root.required("name");
  r.name = name.as_string();
  if (const std::string why = robot_name_problem(r.name); !why.empty())
    name.fail("'name' = '" + r.name + "' cannot name the generated code: " + why + " (docs/robot-file.md, \"Names\")");

  parse_geometry(root.required("geometry"), base_dir, r.geometry);

  {
    const Ctx m = root.required("mesh");
    m.only_keys({"element", "size"});
    if (m.has("element")) {
      const std::string e = m.child("element").as_string();
      if (e == "tet4") r.mesh.element = ElementType::tet4;
      else if (e == "tet10") r.mesh.element = ElementType::tet10;
      else m.child("element").fail("'mesh.element' must be tet4 or tet10, got '" + e + "'");
    }
    // A .msh file carries its own mesh: the size is not used there.
    if (r.geometry.kind == Geometry::Kind::msh) {
      if (m.has("size")) r.mesh.size = m.child("size").length();
    } else {
      r.mesh.size = m.required("size").length();
    }
  }

  {
    const Ctx m = root.required("material");
    m.only_keys({"youngs_modulus", "poisson_ratio", "density", "rayleigh"});
    r.material.youngs_modulus = m.required("youngs_modulus").within(
        limits::youngs_min, limits::youngs_max, " Pa", "from a soft gel to diamond; beyond, K's entries leave double precision");
    const Ctx nu = m.required("poisson_ratio");
    r.material.poisson_ratio = nu.as_double();
    if (r.material.poisson_ratio >= 0.5)
      nu.fail("'material.poisson_ratio' = " + nu.node().Scalar() +
              " is not supported: nu must be < 0.5 (incompressible or nearly incompressible materials "
              "need a mixed formulation, which this linear displacement FEM does not have)");
    nu.within(limits::poisson_min, limits::poisson_max, "",
              "beyond it the displacement elements lock and the model is too stiff");
    r.material.density = m.required("density").within(limits::density_min, limits::density_max, " kg/m^3",
                                                       "from a foam to osmium");
    if (m.has("rayleigh")) {
      const Ctx d = m.child("rayleigh");
      d.only_keys({"mass", "stiffness"});
      if (d.has("mass"))
        r.material.rayleigh_mass = d.child("mass").within(0.0, limits::rayleigh_mass_max, " 1/s", "damping of mass-proportional Rayleigh");
      if (d.has("stiffness"))
        r.material.rayleigh_stiffness =
            d.child("stiffness").within(0.0, limits::rayleigh_stiffness_max, " s", "damping of stiffness-proportional Rayleigh");
    }
  }

  {
    const Ctx f = root.required("fixed");
    f.expect_sequence();
    if (f.node().size() == 0) f.fail("'fixed' must list at least one region (a model needs clamped nodes)");
    for (std::size_t i = 0; i < f.node().size(); ++i) r.fixed.push_back(parse_region(f.item(i)));
  }

  std::set<std::string> names;
  const auto unique_name = [&](const Ctx& at, const std::string& n, const char* what) {
    if (const std::string why = identifier_problem(n); !why.empty())
      at.fail(std::string(what) + " name '" + n + "' at " + at.where() + " must be a C++ identifier: " + why +
              " (docs/robot-file.md, \"Names\")");
    if (!names.insert(n).second) at.fail(std::string("duplicate ") + what + " name '" + n + "' at " + at.where());
  };

  if (root.has("contacts")) {
    std::vector<Ctx> contact_keys;  // per contact case: its `name` (or its `segments.prefix`)
    const Ctx cs = root.child("contacts");
    cs.expect_sequence();
    for (std::size_t i = 0; i < cs.node().size(); ++i) {
      const Ctx c = cs.item(i);
      c.expect_map();
      const std::size_t before = r.contacts.size();
      if (c.has("segments")) {
        c.only_keys({"segments"});
        expand_segments(c.child("segments"), r.contacts);
      } else {
        c.only_keys({"name", "region"});
        ContactSpec s;
        s.name = c.required("name").as_string();
        s.region = parse_region(c.required("region"));
        r.contacts.push_back(std::move(s));
      }
      for (std::size_t k = before; k < r.contacts.size(); ++k) {
        unique_name(c, r.contacts[k].name, "contact");
        const Ctx seg = c.child("segments");
        contact_keys.push_back(!c.has("segments") ? c.child("name") : seg.has("prefix") ? seg.child("prefix") : seg);
      }
    }
    // A case's name becomes a type and a header: the clash rules need every case's name.
    std::vector<std::string> case_names;
    for (const ContactSpec& s : r.contacts) case_names.push_back(s.name);
    for (std::size_t k = 0; k < r.contacts.size(); ++k)
      if (const std::string why = case_name_problem(r.contacts[k].name, r.name, case_names); !why.empty())
        contact_keys[k].fail("contact case '" + r.contacts[k].name + "' at " + contact_keys[k].where() +
                             " cannot name generated code: " + why + " (docs/robot-file.md, \"Names\")");
  }

  names.clear();
  if (root.has("actuation")) {
    const Ctx as = root.child("actuation");
    as.expect_sequence();
    for (std::size_t i = 0; i < as.node().size(); ++i) {
      const Ctx a = as.item(i);
      a.only_keys({"name", "surface"});
      ChamberSpec ch;
      ch.name = a.required("name").as_string();
      unique_name(a, ch.name, "chamber");
      ch.surface = parse_region(a.required("surface"));
      r.actuation.push_back(std::move(ch));
    }
  }

  names.clear();
  if (root.has("sensors")) {
    const Ctx s = root.child("sensors");
    s.only_keys({"imus", "place"});
    if (s.has("imus")) {
      const Ctx imus = s.child("imus");
      imus.expect_sequence();
      for (std::size_t i = 0; i < imus.node().size(); ++i) {
        const Ctx m = imus.item(i);
        m.only_keys({"name", "at"});
        ImuSpec imu;
        imu.name = m.required("name").as_string();
        unique_name(m, imu.name, "IMU");
        imu.at = m.required("at").as_vec3();
        r.sensors.imus.push_back(std::move(imu));
      }
    }
    if (s.has("place")) {
      const int place = s.child("place").as_int();
      if (place < 1) s.child("place").fail("'sensors.place' must be >= 1");
      r.sensors.place = place;
    }
  }

  if (root.has("simulation")) {
    const Ctx s = root.child("simulation");
    s.only_keys({"dt"});
    if (s.has("dt")) {
      r.simulation.dt = s.child("dt").positive();
      s.child("dt").within(0.0, limits::dt_max, " s",
                           "the PMI step of a soft robot's estimator; the random inputs' band limits (docs/simulate-output.md) "
                           "need a sample rate of at least 10 Hz");
    }
  }

  if (root.has("gravity")) {
    const Ctx g = root.child("gravity");
    const Eigen::Vector3d v = g.as_vec3();
    // 1000 m/s^2 (100 g) is far beyond any robot's bench; above it a typo (mm/s^2?) is likelier.
    if (!(v.norm() > 0.0 && v.norm() <= 1000.0))
      g.fail("'gravity' must be a non-zero vector [gx, gy, gz] in m/s^2 of at most 1000 m/s^2 (e.g. [0, 0, -9.81]); "
             "leave the key out for no gravity load");
    r.gravity = v;
  }

  if (root.has("reduction")) {
    const Ctx s = root.child("reduction");
    s.only_keys({"energy", "max_order", "output"});
    if (s.has("energy")) {
      const Ctx e = s.child("energy");
      r.reduction.energy = e.as_double();
      if (!(r.reduction.energy > 0.0 && r.reduction.energy <= 1.0))
        e.fail("'reduction.energy' must be in (0, 1], got " + e.node().Scalar());
    }
    if (s.has("max_order")) {
      r.reduction.max_order = s.child("max_order").as_int();
      if (r.reduction.max_order < 1) s.child("max_order").fail("'reduction.max_order' must be >= 1");
    }
    if (s.has("output")) {
      const std::string o = s.child("output").as_string();
      if (o == "positions") r.reduction.output = ReductionSpec::Output::positions;
      else if (o == "sensors") r.reduction.output = ReductionSpec::Output::sensors;
      else s.child("output").fail("'reduction.output' must be positions or sensors, got '" + o + "'");
    }
  }
  return r;
}

RobotSpec parse_text(const std::string& yaml, const std::filesystem::path& base_dir, const std::string& label) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw RobotFileError(label + ": not valid YAML: " + e.what());
  }
  try {
    return parse(root, base_dir, label);
  } catch (const YAML::Exception& e) {  // a conversion the schema did not foresee: still name the file
    throw RobotFileError(label + ": " + e.what());
  }
}

}  // namespace

std::string pneunet_problem(const PneuNetParams& p) {
  std::ostringstream os;
  if (p.chambers < 1 || p.ribs < 1) {
    os << "chambers and ribs must be >= 1";
    return os.str();
  }
  const int total = p.chambers * p.ribs;
  const double rib = (p.length - (total - 1) * p.gap) / total;
  // A channel reaches `wall` into each rib's cavity, so with ribs > 1 a cavity must be longer than
  // that overlap.
  const double min_rib = (p.ribs > 1 ? 3.0 : 2.0) * p.wall;
  if (!(2.0 * p.wall < p.width)) os << "2 * wall (" << 2 * p.wall << ") must be < width (" << p.width << ")";
  else if (!(p.base_thickness + p.wall < p.height))
    os << "base_thickness + wall (" << p.base_thickness + p.wall << ") must be < height (" << p.height << ")";
  else if (!(rib > min_rib))
    os << "each rib ((length - (chambers * ribs - 1) * gap) / (chambers * ribs) = " << rib
       << ") must be longer than " << (p.ribs > 1 ? "3" : "2") << " * wall (" << min_rib << ")";
  else if (p.ribs > 1 && !(p.channel_width <= p.width - 2.0 * p.wall))
    os << "channel_width (" << p.channel_width << ") must be <= width - 2 * wall (" << p.width - 2 * p.wall << ")";
  else if (p.ribs > 1 && !(p.base_thickness + p.channel_height + p.wall < p.height))
    os << "base_thickness + channel_height + wall (" << p.base_thickness + p.channel_height + p.wall
       << ") must be < height (" << p.height << "): the slots between ribs stop a wall above the channel";
  return os.str();
}

RobotSpec parse_robot(const std::string& yaml, const std::filesystem::path& base_dir) {
  return parse_text(yaml, base_dir, "robot file");
}

RobotSpec load_robot(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) throw RobotFileError(file.string() + ": is a folder, not a robot file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RobotFileError(file.string() + ": cannot open robot file");
  std::ostringstream ss;
  ss << in.rdbuf();
  RobotSpec r = parse_text(ss.str(), file.parent_path(), file.string());
  r.source = file;
  return r;
}

}  // namespace proprio::codegen
