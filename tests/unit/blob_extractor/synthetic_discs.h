#pragma once
/// @file
/// Test images of light discs with known centroids, drawn independently of the extractor.
///
/// Image model (as the default rig of issue 3): background bg_dn plus, per disc, peak_dn times the
/// exact fraction of each pixel's area the disc covers; then a normalised Gaussian blur of
/// sigma blur_px, Gaussian read noise of noise_dn, rounding and clamping to 8 bits. Pixel (i, j)
/// covers [i - 0.5, i + 0.5] x [j - 0.5, j + 0.5] (centre of pixel (0, 0) at (0, 0)).
///
/// A circle's coverage is exact (closed-form area of a disc cut by an axis-aligned rectangle);
/// an ellipse (a tilted disc) is supersampled 32 x 32 in its edge pixels. The symmetric blur keeps
/// the first moment, so the area centroid of every shape is its centre (u, v).

#include <cstdint>
#include <vector>

namespace hpt::blob_extractor::testing {

/// A disc, or the ellipse of a disc tilted by acos(minor_ratio) about an axis at angle_rad.
struct Disc {
  double u_px = 0.0;
  double v_px = 0.0;
  double radius_px = 6.0;    ///< Semi-major axis.
  double minor_ratio = 1.0;  ///< Semi-minor / semi-major, (0, 1]; 1 renders the exact circle.
  double angle_rad = 0.0;    ///< Direction of the major axis from the u axis.
  double peak_dn = 230.0;    ///< Added to the background where the disc covers a pixel fully.
};

struct RenderOptions {
  int width_px = 640;
  int height_px = 480;
  double bg_dn = 20.0;
  double blur_px = 0.8;   ///< Gaussian sigma; 0 disables.
  double noise_dn = 2.0;  ///< Gaussian sigma; 0 disables.
  std::uint32_t seed = 1;
};

/// Exact area of the disc of radius r centred at (cu, cv) inside [u0, u1] x [v0, v1].
double DiscRectangleArea(double cu, double cv, double r, double u0, double u1, double v0, double v1);

/// Renders the discs; row-major, stride = width.
std::vector<std::uint8_t> RenderDiscs(const std::vector<Disc>& discs, const RenderOptions& opt);

}  // namespace hpt::blob_extractor::testing
