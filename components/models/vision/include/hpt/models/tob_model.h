#pragma once
/// @file
/// The target object (TOB): three planar circular light sources A, B, C on a triangle, the TOB
/// frame G of eqs. (7)-(8) and the driver tip P of eq. (9) (section 4 of the paper).
///
/// Conventions:
///  - G's origin is the mean of the three source centres. With Ra = GA and Rb = GB (eq. 7):
///    U = -Ra, W = Rb x Ra, V = W x U; u, v, w are their unit vectors and R = [u v w].
///  - The source positions of the config are given in G itself, so they must satisfy eq. (7):
///    mean zero, A on the negative u axis, B at positive v, all in the plane w = 0. The default
///    A = (-30, 0, 0), B = (15, 15, 0), C = (15, -15, 0) mm does.
///  - The light-emitting side faces +w; for a visible TOB, w points toward the camera
///    (w . g < 0 for the origin g of G in C).
///  - The tip frame P is parallel to G (the paper's G_R_P = I); X_G_P is a translation.

#include <Eigen/Core>
#include <array>
#include <optional>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"
#include "hpt/core/pose.h"

namespace hpt::models {

/// The TOB geometry. Lengths mm.
struct TobModelConfig {
  Eigen::Vector3d source_a_mm{-30.0, 0.0, 0.0};  ///< centre of source A in G, mm
  Eigen::Vector3d source_b_mm{15.0, 15.0, 0.0};  ///< centre of source B in G, mm
  Eigen::Vector3d source_c_mm{15.0, -15.0, 0.0};  ///< centre of source C in G, mm
  double disc_diameter_mm = 8.0;                  ///< diameter of each planar source, mm, > 0
  Eigen::Vector3d tip_mm{0.0, 0.0, -120.0};       ///< driver tip P in G (X_G_P translation), mm
  double min_side_difference_mm = 2.0;            ///< the triangle must not be equilateral: at
                                                  ///< least two side lengths differ by this, mm

  template <typename A>
  void Serialize(A* a) {
    a->Visit("source_a_mm", &source_a_mm);
    a->Visit("source_b_mm", &source_b_mm);
    a->Visit("source_c_mm", &source_c_mm);
    a->Visit("disc_diameter_mm", &disc_diameter_mm);
    a->Visit("tip_mm", &tip_mm);
    a->Visit("min_side_difference_mm", &min_side_difference_mm);
  }
  /// Checks the diameter, a non-degenerate, identifiable (non-equilateral) triangle, discs that
  /// do not overlap, and that the sources are expressed in their own eq. (7) frame (the error
  /// then gives the coordinates they would have).
  Status Validate() const;
};

/// Eqs. (7)-(8): X_C_G from the centres of A, B, C in any frame C. nullopt when the points are
/// (nearly) collinear or coincident (|Rb x Ra| < 1e-9 mm^2).
std::optional<Pose> TobFrameFromSources(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// Which measured point is A, B and C.
struct SourceIdentification {
  std::array<int, 3> index{0, 1, 2};  ///< index[0] is the measured point that is A, [1] B, [2] C
  double rms_side_error_mm = 0.0;     ///< RMS difference of the three side lengths to the model
  double margin_mm = 0.0;             ///< RMS error of the best rejected assignment minus the chosen one
};

/// A validated TOB model.
class TobModel {
 public:
  /// Validates (kInvalidConfig naming the fields) and builds.
  static Expected<TobModel> Create(const TobModelConfig& config);

  const TobModelConfig& config() const { return config_; }
  /// Source centres A, B, C in G, mm.
  const std::array<Eigen::Vector3d, 3>& sources_G() const { return sources_; }
  /// Side lengths |BC|, |CA|, |AB| (the side opposite A, B, C), mm.
  const std::array<double, 3>& sides_mm() const { return sides_; }
  double disc_radius_mm() const { return config_.disc_diameter_mm / 2.0; }
  /// X_G_P of eq. (9): the tip frame, parallel to G.
  Pose X_G_P() const { return MakeTranslation(config_.tip_mm.x(), config_.tip_mm.y(), config_.tip_mm.z()); }

  /// Identifies A, B, C among three unordered measured centres (in the camera frame C, mm):
  /// every assignment whose normal w = Rb x Ra points toward the camera (w . g < 0, camera at
  /// C's origin) is scored by its side-length error, and the best is kept. For the default
  /// isosceles triangle the side lengths fix A and the normal separates B from C. nullopt when
  /// the points are degenerate or no assignment faces the camera.
  std::optional<SourceIdentification> Identify(const std::array<Eigen::Vector3d, 3>& points_C) const;

  /// The smallest difference between the distance |p - q| and any model side length, mm: how
  /// well two measured points fit being two TOB sources.
  double PairDistanceError(double distance_mm) const;

 private:
  TobModel() = default;
  TobModelConfig config_;
  std::array<Eigen::Vector3d, 3> sources_;
  std::array<double, 3> sides_{};
};

}  // namespace hpt::models
