#pragma once
/// @file
/// The image of a planar circular light source through the PSVS (section 4 of the paper: the
/// sources are planar discs). Under perspective a tilted disc images to an ellipse whose centre
/// is not the projection of the disc centre, and lens distortion bends it further; the blob
/// extractor measures the centroid of the imaged area. This header gives both, exactly, so that
/// the renderer reports them as ground truth and the tracker can correct the difference (the
/// "tilted-disc bias", about 0.01-0.03 px at 45 deg and 450-750 mm).

#include <Eigen/Core>

#include "hpt/models/psvs_camera.h"

namespace hpt::models {

/// One disc in one view, in sensor (distorted) pixels unless said otherwise.
struct ImagedDisc {
  bool visible = false;   ///< in front of the view and facing it (emitting side toward it)
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();         ///< projected disc centre
  Eigen::Vector2d area_centroid_px = Eigen::Vector2d::Zero();  ///< centroid of the imaged disc area
  Eigen::Vector2d centre_ideal_px = Eigen::Vector2d::Zero();   ///< projected centre, no distortion
  double area_px2 = 0.0;                                       ///< imaged area, px^2
  Eigen::Vector4d bbox_px = Eigen::Vector4d::Zero();           ///< (u_min, v_min, u_max, v_max)
};

/// Images a disc of `radius_mm` centred at `centre_C` (mm, in C) lying in the plane spanned by
/// the first two columns of `R_C_G` and emitting toward its third column, into view 0 (right)
/// or 1 (left). The area centroid comes from Green's theorem on the distorted boundary
/// (`boundary_points` vertices; 256 gives the centroid to better than 1e-5 px for the default
/// rig). Never throws; `visible` is false when the disc is behind the view or seen from behind.
ImagedDisc ImageDisc(const PsvsCamera& camera, int view, const Eigen::Vector3d& centre_C,
                     const Eigen::Matrix3d& R_C_G, double radius_mm, int boundary_points = 256);

}  // namespace hpt::models
