#include "hpt/blob_extractor/blob_extractor_config.h"

#include <string>

namespace hpt::blob_extractor {

std::span<const EnumName<CrossTemplate>> EnumNames(CrossTemplate) {
  static constexpr EnumName<CrossTemplate> kNames[] = {{CrossTemplate::k9x9, "9x9"},
                                                       {CrossTemplate::k5x5, "5x5"}};
  return kNames;
}

std::span<const EnumName<GreyBackground>> EnumNames(GreyBackground) {
  static constexpr EnumName<GreyBackground> kNames[] = {
      {GreyBackground::kThreshold, "threshold"}, {GreyBackground::kLocalBorderMean, "local_border_mean"}};
  return kNames;
}

Status BlobExtractorConfig::Validate() const {
  ConfigProblems p;
  auto in = [](int v, int lo, int hi) { return v >= lo && v <= hi; };
  p.Check(in(width_px, 16, 8192), "width_px", ValueToString(width_px) + " is outside [16, 8192]");
  p.Check(in(height_px, 16, 8192), "height_px", ValueToString(height_px) + " is outside [16, 8192]");
  p.Check(in(threshold_dn, 0, 255), "threshold_dn", ValueToString(threshold_dn) + " is outside [0, 255]");
  p.Check(mask_row_low_px >= 0, "mask_row_low_px", ValueToString(mask_row_low_px) + " must be >= 0");
  p.Check(mask_row_high_px >= 0, "mask_row_high_px", ValueToString(mask_row_high_px) + " must be >= 0");
  p.Check(mask_row_low_px + mask_row_high_px < height_px, "mask_row_low_px",
          ValueToString(mask_row_low_px) + " + mask_row_high_px " + ValueToString(mask_row_high_px) +
              " masks every one of the " + ValueToString(height_px) + " rows");
  p.Check(in(window_px, 8, 1024), "window_px", ValueToString(window_px) + " is outside [8, 1024]");
  p.Check(window_px > 2 * CrossHalf(cross), "window_px",
          ValueToString(window_px) + " is too small for the cross template");
  p.Check(min_area_px >= 1, "min_area_px", ValueToString(min_area_px) + " must be >= 1");
  p.Check(max_area_px >= min_area_px, "max_area_px",
          ValueToString(max_area_px) + " is below min_area_px " + ValueToString(min_area_px));
  p.Check(static_cast<long long>(max_area_px) <= static_cast<long long>(window_px) * window_px, "max_area_px",
          ValueToString(max_area_px) + " exceeds window_px^2 = " + ValueToString(window_px * window_px));
  p.Check(in(grey_margin_px, 1, 16), "grey_margin_px", ValueToString(grey_margin_px) + " is outside [1, 16]");
  p.Check(in(grey_floor_dn, 0, 255), "grey_floor_dn", ValueToString(grey_floor_dn) + " is outside [0, 255]");
  p.Check(in(expected_blobs, 1, 16), "expected_blobs", ValueToString(expected_blobs) + " is outside [1, 16]");
  p.Check(in(track_margin_px, 2, 512), "track_margin_px", ValueToString(track_margin_px) + " is outside [2, 512]");
  p.Check(in(full_search_period, 0, 100000), "full_search_period",
          ValueToString(full_search_period) + " is outside [0, 100000]");
  p.Check(disc_area_tolerance >= 0.01 && disc_area_tolerance <= 1.0, "disc_area_tolerance",
          ValueToString(disc_area_tolerance) + " is outside [0.01, 1]");
  p.Check(disc_extent_tolerance >= 1.0 && disc_extent_tolerance <= 4.0, "disc_extent_tolerance",
          ValueToString(disc_extent_tolerance) + " is outside [1, 4]");
  p.Check(disc_skew_tolerance > 0.0 && disc_skew_tolerance <= 10.0, "disc_skew_tolerance",
          ValueToString(disc_skew_tolerance) + " is outside (0, 10]");
  return p.ToStatus("blob extractor config");
}

}  // namespace hpt::blob_extractor
