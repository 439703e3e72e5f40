#pragma once
// Marker registration (thesis (5.1)-(5.4), MATH.md §10): the nominal site of each motion-capture
// marker on the body, the rigid map from the camera's frame to the model's found on a rest frame
// (robust to a few wrong markers), and each marker bound to the element that holds its site,
// p_markers = T_m S_m x. Offline: allocates, throws RecordingError or ModelError with names.
#include <Eigen/Core>
#include <filesystem>
#include <iosfwd>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/recordings.hpp"

namespace proprio::codegen {

/// A marker's nominal site on the body at rest, in the model's frame (m).
struct MarkerSite {
  std::string name;
  Eigen::Vector3d at = Eigen::Vector3d::Zero();
};

/// A marker-sites file (docs/recordings.md): one `name x y z` line per marker (metres, blanks
/// between fields), `#` starts a comment. Throws RecordingError naming the line: a line without
/// four fields, a coordinate that is not a finite number, a name given twice.
std::vector<MarkerSite> parse_marker_sites(std::istream& in, const std::string& source);
std::vector<MarkerSite> read_marker_sites(const std::filesystem::path& file);
void write_marker_sites(const std::filesystem::path& file, const std::vector<MarkerSite>& sites);

/// p_model = rotation p_camera + translation.
struct RigidTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return rotation * p + translation; }
};
/// {"rotation": [[row 0], [row 1], [row 2]], "translation_m": [x, y, z]}, as report files write it.
nlohmann::json to_json(const RigidTransform& transform);

/// The least-squares rotation and translation taking `from` (3 x k) onto `to` (Kabsch: the SVD of
/// the centred cross-covariance, the sign fixed so that det = +1; no scale). k >= 3 points not on
/// one line, else ModelError.
RigidTransform fit_rigid(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to);

struct RegistrationOptions {
  std::size_t frame = 0;          ///< the record's frame with the robot at rest
  double outlier_distance = 5e-3; ///< a marker farther than this (m) from its site after the fit is wrong
  int max_outliers = 2;           ///< more wrong markers than this: the fit is refused
};

/// The camera-to-model map of a marker record. Every marker of the record needs a site (by name).
/// Robust to up to max_outliers wrong markers (swapped, misplaced): of the rigid fits to every
/// three markers seen in the rest frame (20,000 triples at most, drawn evenly beyond), the one that
/// puts the most markers within outlier_distance of their sites is refitted on those (fit_rigid()).
struct Registration {
  RigidTransform camera_to_model;
  std::vector<double> residual;  ///< per marker of the record, |site - mapped marker| (m); NaN if not seen
  std::vector<bool> inlier;      ///< used in the final fit
  double rms = 0.0;              ///< over the inliers (m)
};
/// Throws RecordingError naming the markers: one without a site, fewer than three seen in the rest
/// frame, more than max_outliers beyond outlier_distance.
Registration register_markers(const MarkerRecord& record, const std::vector<MarkerSite>& sites,
                              const RegistrationOptions& options = {});

/// A marker record of the robot at rest (`--rest FILE`, the same camera) as the one rest frame
/// register_markers() takes (its frame 0): each of `markers` (the registered record's, in its
/// order) at its mean position over the frames that see it (rest_mean()), NaN for a marker the
/// rest record never sees or does not have. Averaging takes the markers' noise down by the square
/// root of the frames. Throws RecordingError naming `source` for a record without frames.
MarkerRecord rest_frame(const MarkerRecord& rest, const std::vector<std::string>& markers, const std::string& source);

/// `count` marker sites spread over the body's surface: boundary vertices not clamped, the first
/// the farthest from the clamped nodes' centroid, each next the farthest from those chosen
/// (deterministic). Named m1, m2, ... Throws ModelError when the surface has fewer such vertices.
std::vector<MarkerSite> spread_marker_sites(const FemModel& model, int count);

/// T_m S_m (MATH.md §10): rows 3j..3j+2 give marker j's displacement from the free dofs (its site's
/// element's shape functions, point_interpolation()). A site farther than `max_distance` (m) from
/// the body is refused by name (ModelError).
SparseMatrix marker_operator(const FemModel& model, const std::vector<MarkerSite>& sites, double max_distance);

}  // namespace proprio::codegen
