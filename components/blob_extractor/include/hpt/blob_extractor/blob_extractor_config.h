#pragma once
/// @file
/// Configuration of the blob extractor (the paper's section 4, steps 2-4; GUI of Figure 5:
/// "Threshold", "Mask Row Low", "Mask Row High", inversion).

#include <span>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"

namespace hpt::blob_extractor {

/// The seed template of the paper's Figure 6: a pixel is a seed when it is the centre of a cross
/// whose every pixel is "on" (part of a shape).
enum class CrossTemplate {
  k9x9,  ///< The paper's 9x9 cross: 17 pixels (centre, +-4 along the row and the column).
  k5x5,  ///< The 5x5 cross of the appendix: 9 pixels (centre, +-2).
};
std::span<const EnumName<CrossTemplate>> EnumNames(CrossTemplate);

/// Half-length of a cross arm, px (4 for 9x9, 2 for 5x5).
constexpr int CrossHalf(CrossTemplate t) { return t == CrossTemplate::k9x9 ? 4 : 2; }

/// How the grey-weighted centroid estimates the background it subtracts.
///
/// Both estimators weight a pixel by w = max(0, g - b) with g the grey value after the optional
/// inversion (255 - g when `invert`), and take the weighted mean of the pixel centres.
enum class GreyBackground {
  /// b = threshold_dn; only the shape's own pixels (g >= T) count. The weight is continuous
  /// (zero at the shape's edge), so the pixel-membership jitter of the binary mean at the edge
  /// hardly moves it, but the blur tail below T is lost. Cheapest: computed during the fill.
  /// At the default rig about 0.02 px RMS (the binary mean: about 0.09 px).
  kThreshold,
  /// b = mean of the pixels on the border of the shape's bounding box grown by grey_margin_px
  /// (the local background), plus grey_floor_dn so that background noise is clipped to zero;
  /// every pixel of the grown box counts. Uses the blur tail too: about 0.006 px RMS at the
  /// default rig (the default). Assumes no other shape within grey_margin_px of the box.
  kLocalBorderMean,
};
std::span<const EnumName<GreyBackground>> EnumNames(GreyBackground);

/// Every knob of the extractor; defaults fit the default rig (docs/architecture.md section 3): 640x480,
/// background about 20 DN, source peak about 250 DN, discs of radius 5-9 px, tilts up to 45 deg.
struct BlobExtractorConfig {
  /// Expected image width and height, px. Any size in [16, 8192]; the rig uses 640x480 or
  /// 1280x1024. An image of another size is rejected.
  int width_px = 640;
  int height_px = 480;
  /// Threshold T, DN in [0, 255]: a pixel is "on" when g >= T (g after inversion).
  int threshold_dn = 128;
  /// Inversion (step 3): shapes are dark on a bright background; g is replaced by 255 - g
  /// before the threshold and the grey weights.
  bool invert = false;
  /// Row mask (step 2), px >= 0: the first mask_row_low_px rows (v < low) and the last
  /// mask_row_high_px rows (v >= height - high) are off. 0 and 0 disable the mask.
  int mask_row_low_px = 0;
  int mask_row_high_px = 0;
  /// Seed template (Figure 6). The default is the 5x5 cross because at the default rig a 45 deg
  /// tilted disc at 750 mm has a minor semi-axis of 3.7 px, which the 9x9 cross (+-4 px) rejects.
  CrossTemplate cross = CrossTemplate::k5x5;
  /// Side of the square propagation window, px in [8, 1024]: a shape wider or taller than it is
  /// rejected as too large (a reflection, a saturated area). The test is the shape's extent, so a
  /// shape up to window_px across is accepted wherever the row scan first meets it.
  int window_px = 96;
  /// Accepted shape area, px: min in [1, max], max in [min, window_px^2]. The smallest disc of
  /// the default rig (radius 5.3 px, 45 deg tilt) covers about 60 px; 30 rejects 5x5 glints.
  int min_area_px = 30;
  int max_area_px = 4000;
  /// Grey-weighted centroid: background estimator (see GreyBackground), the margin by which the
  /// bounding box grows for kLocalBorderMean (px in [1, 16]) and the floor over the local
  /// background (DN in [0, 255]).
  GreyBackground grey_background = GreyBackground::kLocalBorderMean;
  int grey_margin_px = 3;
  int grey_floor_dn = 8;
  /// Tracking: when the previous image gave at least expected_blobs blobs, search only windows
  /// around their predicted positions; fall back to a full search when any is missing.
  bool tracking = true;
  /// Blobs a complete image holds (6 for the three-source TOB seen twice), in [1, 16].
  int expected_blobs = 6;
  /// Half-side of a tracking search window around the predicted centre, px in [2, 512]; the
  /// window also grows by the blob's last half-extent.
  int track_margin_px = 12;
  /// Constant-velocity prediction of the next centre from the last two (false: last position).
  bool predict_velocity = true;
  /// While tracking, every full_search_period-th image is searched in full all the same (images
  /// in [0, 100000]; 0: never): a glint that stood in for an occluded source would otherwise keep
  /// its window, and the source, back in view elsewhere, would never be found again. The default
  /// re-checks about once a second at the rig's 35 images per second.
  int full_search_period = 32;
  /// Disc test (Blob::not_disc): a shape is not an imaged disc when its area / (4 pi sqrt(det M))
  /// lies outside [1 - disc_area_tolerance, 1 + disc_area_tolerance] (in [0.01, 1]) or its
  /// farthest pixel lies beyond disc_extent_tolerance (in [1, 4]) times the equivalent ellipse's
  /// edge. On 1800 discs of the default rig (radius 5-9 px, tilts up to 45 deg, 450-750 mm, read
  /// noise) |ratio - 1| stays below 0.023 and the extent below 1.035; a glint of sigma >= 1.5 px
  /// touching a disc pushes the extent above 1.05 (tests/unit/tob_tracker/failure_modes_test.cc).
  double disc_area_tolerance = 0.035;
  double disc_extent_tolerance = 1.05;
  /// The grey weights' skewness (Blob::grey_skew) beyond which a shape is not a disc, in (0, 10]:
  /// a faint glint next to a disc barely changes the thresholded shape but skews its weights.
  double disc_skew_tolerance = 0.02;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("width_px", &width_px);
    a->Visit("height_px", &height_px);
    a->Visit("threshold_dn", &threshold_dn);
    a->Visit("invert", &invert);
    a->Visit("mask_row_low_px", &mask_row_low_px);
    a->Visit("mask_row_high_px", &mask_row_high_px);
    a->Visit("cross", &cross);
    a->Visit("window_px", &window_px);
    a->Visit("min_area_px", &min_area_px);
    a->Visit("max_area_px", &max_area_px);
    a->Visit("grey_background", &grey_background);
    a->Visit("grey_margin_px", &grey_margin_px);
    a->Visit("grey_floor_dn", &grey_floor_dn);
    a->Visit("tracking", &tracking);
    a->Visit("expected_blobs", &expected_blobs);
    a->Visit("track_margin_px", &track_margin_px);
    a->Visit("predict_velocity", &predict_velocity);
    a->Visit("full_search_period", &full_search_period);
    a->Visit("disc_area_tolerance", &disc_area_tolerance);
    a->Visit("disc_extent_tolerance", &disc_extent_tolerance);
    a->Visit("disc_skew_tolerance", &disc_skew_tolerance);
  }

  /// Every problem at once, each naming its field and value (kInvalidConfig).
  Status Validate() const;
};

}  // namespace hpt::blob_extractor
