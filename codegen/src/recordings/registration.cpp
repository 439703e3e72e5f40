// Marker registration (registration.hpp): sites file, robust rigid fit, marker operator.
#include "proprio/codegen/registration.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <istream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "io/number_text.hpp"
#include "proprio/codegen/error.hpp"
#include "recordings/cells.hpp"

namespace proprio::codegen {
namespace {

/// Triples (i, j, k), i < j < k < n: all of them, or `cap` spread evenly over the lexicographic order.
std::vector<std::array<int, 3>> triples(int n, std::size_t cap) {
  std::vector<std::array<int, 3>> all;
  const double count = static_cast<double>(n) * (n - 1) * (n - 2) / 6.0;
  const double stride = std::max(1.0, count / static_cast<double>(cap));
  double next = 0.0, index = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = j + 1; k < n; ++k, index += 1.0)
        if (index >= next) {
          all.push_back({i, j, k});
          next += stride;
        }
  return all;
}

std::string names_of(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "`" : ", `") + n + "`";
  return s;
}

}  // namespace

std::vector<MarkerSite> parse_marker_sites(std::istream& in, const std::string& source) {
  std::vector<MarkerSite> sites;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string w; fields >> w;) f.push_back(w);
    if (f.empty()) continue;
    const std::string at = source + ": line " + std::to_string(number);
    if (f.size() != 4)
      throw RecordingError(at + ": " + std::to_string(f.size()) + " fields, expected `name x y z` (metres)");
    MarkerSite s{f[0], {}};
    for (int a = 0; a < 3; ++a) {
      double v;
      std::string problem = recordings::parse_cell(f[static_cast<std::size_t>(a + 1)], v);
      if (problem.empty() && std::isnan(v)) problem = "`" + f[static_cast<std::size_t>(a + 1)] + "` is not a number";
      if (!problem.empty()) throw RecordingError(at + ", field " + std::to_string(a + 2) + " (" + "xyz"[a] + " of `" + s.name + "`): " + problem);
      s.at[a] = v;
    }
    for (const MarkerSite& o : sites)
      if (o.name == s.name) throw RecordingError(at + ": marker `" + s.name + "` has a site already");
    sites.push_back(s);
  }
  if (in.bad()) throw RecordingError(source + ": read error after line " + std::to_string(number));
  return sites;
}

std::vector<MarkerSite> read_marker_sites(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw RecordingError(file.string() + ": cannot open for reading");
  return parse_marker_sites(in, file.string());
}

void write_marker_sites(const std::filesystem::path& file, const std::vector<MarkerSite>& sites) {
  std::string text = "# marker sites: name x y z (m, the model's frame at rest)\n";
  for (const MarkerSite& s : sites) {
    text += s.name;
    for (int a = 0; a < 3; ++a) {
      text += ' ';
      detail::append_number(text, s.at[a]);
    }
    text += '\n';
  }
  recordings::write_text(file, text);
}

nlohmann::json to_json(const RigidTransform& c) {
  const Eigen::Matrix3d& R = c.rotation;
  return {{"rotation", {{R(0, 0), R(0, 1), R(0, 2)}, {R(1, 0), R(1, 1), R(1, 2)}, {R(2, 0), R(2, 1), R(2, 2)}}},
          {"translation_m", {c.translation.x(), c.translation.y(), c.translation.z()}}};
}

RigidTransform fit_rigid(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to) {
  if (from.cols() != to.cols() || from.cols() < 3) throw ModelError("fit_rigid: needs three or more point pairs");
  const Eigen::Vector3d cf = from.rowwise().mean(), ct = to.rowwise().mean();
  const Eigen::Matrix3Xd a = from.colwise() - cf, b = to.colwise() - ct;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(b * a.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d s = svd.singularValues();
  if (!(s[1] > 1e-12 * std::max(s[0], 1e-300)))
    throw ModelError("fit_rigid: the points lie on one line (no rotation about it is determined)");
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  RigidTransform t;
  t.rotation = svd.matrixU() * D * svd.matrixV().transpose();
  t.translation = ct - t.rotation * cf;
  return t;
}

Registration register_markers(const MarkerRecord& record, const std::vector<MarkerSite>& sites,
                              const RegistrationOptions& o) {
  if (o.frame >= record.frames())
    throw RecordingError("marker registration: rest frame " + std::to_string(o.frame) + " of a record with " +
                         std::to_string(record.frames()) + " frames");
  if (!(o.outlier_distance > 0.0) || !std::isfinite(o.outlier_distance) || o.max_outliers < 0)
    throw RecordingError("marker registration: outlier_distance must be a positive distance and max_outliers >= 0");
  const std::size_t m = record.markers.size();
  std::vector<std::string> no_site;
  std::vector<int> seen;  // markers seen in the rest frame
  Eigen::Matrix3Xd camera(3, static_cast<Eigen::Index>(m)), model(3, static_cast<Eigen::Index>(m));
  for (std::size_t j = 0; j < m; ++j) {
    const auto site = std::find_if(sites.begin(), sites.end(), [&](const MarkerSite& s) { return s.name == record.markers[j]; });
    if (site == sites.end()) {
      no_site.push_back(record.markers[j]);
      continue;
    }
    model.col(static_cast<Eigen::Index>(j)) = site->at;
    camera.col(static_cast<Eigen::Index>(j)) = record.positions.col(static_cast<Eigen::Index>(o.frame)).segment<3>(3 * static_cast<Eigen::Index>(j));
    if (camera.col(static_cast<Eigen::Index>(j)).allFinite()) seen.push_back(static_cast<int>(j));
  }
  if (!no_site.empty()) throw RecordingError("marker registration: no site for marker " + names_of(no_site));
  if (seen.size() < 3)
    throw RecordingError("marker registration: " + std::to_string(seen.size()) + " markers seen in rest frame " +
                         std::to_string(o.frame) + ", at least 3 needed");

  auto residuals = [&](const RigidTransform& t) {
    std::vector<double> r(m, std::numeric_limits<double>::quiet_NaN());
    for (int j : seen) r[static_cast<std::size_t>(j)] = (t.apply(camera.col(j)) - model.col(j)).norm();
    return r;
  };
  auto subset = [&](const std::vector<int>& idx, const Eigen::Matrix3Xd& p) {
    Eigen::Matrix3Xd s(3, static_cast<Eigen::Index>(idx.size()));
    for (std::size_t i = 0; i < idx.size(); ++i) s.col(static_cast<Eigen::Index>(i)) = p.col(idx[i]);
    return s;
  };
  // Consensus over triples: most markers within outlier_distance, then the smallest sum of their residuals.
  std::vector<int> best_inliers;
  double best_sum = std::numeric_limits<double>::infinity();
  for (const auto& tr : triples(static_cast<int>(seen.size()), 20000)) {
    const std::vector<int> idx{seen[static_cast<std::size_t>(tr[0])], seen[static_cast<std::size_t>(tr[1])],
                               seen[static_cast<std::size_t>(tr[2])]};
    RigidTransform t;
    try {
      t = fit_rigid(subset(idx, camera), subset(idx, model));
    } catch (const ModelError&) {
      continue;  // three markers on a line
    }
    const std::vector<double> r = residuals(t);
    std::vector<int> in;
    double sum = 0.0;
    for (int j : seen)
      if (r[static_cast<std::size_t>(j)] <= o.outlier_distance) {
        in.push_back(j);
        sum += r[static_cast<std::size_t>(j)];
      }
    if (in.size() > best_inliers.size() || (in.size() == best_inliers.size() && sum < best_sum)) {
      best_inliers = in;
      best_sum = sum;
    }
  }
  if (best_inliers.size() < 3)
    throw RecordingError("marker registration: no rigid map puts three markers within " +
                         detail::number_text(o.outlier_distance) + " m of their sites (markers on one line, or the sites do not match the rest frame)");
  Registration reg;
  reg.camera_to_model = fit_rigid(subset(best_inliers, camera), subset(best_inliers, model));
  reg.residual = residuals(reg.camera_to_model);
  reg.inlier.assign(m, false);
  std::string wrong;
  int wrong_count = 0;
  double sq = 0.0;
  int used = 0;
  for (int j : seen) {
    const double r = reg.residual[static_cast<std::size_t>(j)];
    if (r <= o.outlier_distance) {
      reg.inlier[static_cast<std::size_t>(j)] = true;
      sq += r * r;
      ++used;
    } else {
      wrong += (wrong_count++ ? ", `" : "`") + record.markers[static_cast<std::size_t>(j)] + "` (" + detail::number_text(r) + " m)";
    }
  }
  if (wrong_count > o.max_outliers)
    throw RecordingError("marker registration: " + std::to_string(wrong_count) + " markers lie farther than " +
                         detail::number_text(o.outlier_distance) + " m from their sites after the fit, more than the " +
                         std::to_string(o.max_outliers) + " allowed: " + wrong);
  reg.rms = used > 0 ? std::sqrt(sq / used) : 0.0;
  return reg;
}

MarkerRecord rest_frame(const MarkerRecord& rest, const std::vector<std::string>& markers, const std::string& source) {
  if (rest.frames() == 0) throw RecordingError(source + ": no frames, so no rest frame");
  const Eigen::VectorXd mean = rest_mean(rest.positions);
  MarkerRecord out;
  out.markers = markers;
  out.t = {rest.t.front()};
  out.positions = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(3 * markers.size()), std::nan(""));
  for (std::size_t j = 0; j < markers.size(); ++j) {
    const auto it = std::find(rest.markers.begin(), rest.markers.end(), markers[j]);
    if (it != rest.markers.end())
      out.positions.col(0).segment<3>(static_cast<Eigen::Index>(3 * j)) = mean.segment<3>(3 * (it - rest.markers.begin()));
  }
  return out;
}

std::vector<MarkerSite> spread_marker_sites(const FemModel& model, int count) {
  const Mesh& mesh = model.mesh;
  std::vector<char> candidate(static_cast<std::size_t>(mesh.node_count()), 0);
  for (int f = 0; f < mesh.boundary.cols(); ++f)
    for (int k = 0; k < 3; ++k) candidate[static_cast<std::size_t>(mesh.boundary(k, f))] = 1;
  Eigen::Vector3d clamped = Eigen::Vector3d::Zero();
  for (int i : model.clamped_nodes) {
    candidate[static_cast<std::size_t>(i)] = 0;
    clamped += mesh.nodes.col(i);
  }
  if (!model.clamped_nodes.empty()) clamped /= static_cast<double>(model.clamped_nodes.size());
  std::vector<int> nodes;
  for (int i = 0; i < mesh.node_count(); ++i)
    if (candidate[static_cast<std::size_t>(i)]) nodes.push_back(i);
  if (count < 1 || static_cast<std::size_t>(count) > nodes.size())
    throw ModelError("marker sites: " + std::to_string(count) + " asked, the surface has " + std::to_string(nodes.size()) +
                     " free boundary vertices");
  // farthest-point sampling; distance to the chosen set, starting from the clamp's centroid
  std::vector<double> d(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) d[i] = (mesh.nodes.col(nodes[i]) - clamped).norm();
  std::vector<MarkerSite> sites;
  for (int s = 0; s < count; ++s) {
    const std::size_t pick = static_cast<std::size_t>(std::max_element(d.begin(), d.end()) - d.begin());
    const Eigen::Vector3d p = mesh.nodes.col(nodes[pick]);
    MarkerSite site{std::to_string(s + 1), p};
    site.name.insert(site.name.begin(), 'm');
    sites.push_back(std::move(site));
    for (std::size_t i = 0; i < nodes.size(); ++i) d[i] = std::min(d[i], (mesh.nodes.col(nodes[i]) - p).norm());
  }
  return sites;
}

SparseMatrix marker_operator(const FemModel& model, const std::vector<MarkerSite>& sites, double max_distance) {
  SparseMatrix T(3 * static_cast<Eigen::Index>(sites.size()), model.n());
  std::vector<Eigen::Triplet<double>> triplets;
  for (std::size_t j = 0; j < sites.size(); ++j) {
    SparseMatrix row;
    try {
      row = point_interpolation(model, sites[j].at, max_distance);
    } catch (const ModelError& e) {
      throw ModelError("marker `" + sites[j].name + "`: its site is not on the body within " + detail::number_text(max_distance) +
                       " m (" + e.what() + ")");
    }
    for (int k = 0; k < row.outerSize(); ++k)
      for (SparseMatrix::InnerIterator it(row, k); it; ++it)
        triplets.emplace_back(3 * static_cast<Eigen::Index>(j) + it.row(), it.col(), it.value());
  }
  T.setFromTriplets(triplets.begin(), triplets.end());
  return T;
}

}  // namespace proprio::codegen
