#pragma once
/// @file
/// The blob extractor: the paper's section 4, steps 2-4 (threshold T, optional row mask,
/// optional inversion, a seed on the cross template of Figure 6, propagation of the seed over its
/// shape inside a small window, the centroid as the mean of the shape's pixels), plus a
/// grey-weighted centroid and tracking in windows around the last positions.
///
/// Pixel coordinates: u = column, v = row, the centre of pixel (0, 0) at (0, 0) (as OpenCV).
///
/// Algorithm (one image):
///  1. Rows are scanned with a vectorised threshold test. Only every (2h+1)-th row is scanned
///     (h = cross half-length): a seed's vertical arm covers 2h+1 consecutive "on" rows, so every
///     shape that holds a seed meets a scanned row. Masked rows are never scanned nor entered.
///  2. An unvisited "on" pixel of a scanned row starts a 4-connected flood fill of its shape.
///     While filling, the cross template is evaluated on the shape's pixels (only on them, and
///     only until one passes): the first passing pixel is the seed. Shapes without a seed (noise
///     specks, thin glints and scratches), shapes outside the area limits, shapes wider or
///     taller than window_px (the propagation window, which holds a shape wherever the scan met
///     it) and shapes reaching the image border or a masked row are rejected. A rejected shape
///     is still filled to its end, so that no remnant of a large bright area is taken for a blob.
///  3. Binary centroid = mean of the shape's pixel coordinates (the paper's). Grey-weighted
///     centroid = weighted mean with w = max(0, g - b), b per GreyBackground. The shape's second
///     moments test it against an imaged disc (an ellipse: Blob::not_disc), and a shape whose
///     grey support is cut by the border is flagged (Blob::touches_border) and measured on its
///     own pixels only.
///  4. Tracking: if the previous image gave >= expected_blobs blobs, only windows around their
///     predicted centres are searched; the blob nearest the prediction is kept. If any expected
///     blob is missing, the whole image is searched again (fallback) and its result returned.
///     Every full_search_period-th tracked image is searched in full all the same (scheduled), so
///     that a shape that took a source's window cannot hold it for good.
///     Prediction: constant velocity from the last two images (after a full search, from a
///     one-to-one nearest pairing with the image before, when both have as many blobs).
///
/// No allocation after construction: a uint16 "visited" stamp map of the image's size (cleared
/// only when the stamp wraps), a fill stack and the fixed-capacity output are preallocated.
/// Not thread-safe: one extractor per image stream.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "hpt/blob_extractor/blob_extractor_config.h"
#include "hpt/core/expected.h"

namespace hpt::blob_extractor {

/// A borrowed, read-only mono8 image. The pointer must stay valid during Extract().
struct ImageView {
  const std::uint8_t* data = nullptr;  ///< Row 0, column 0.
  int width_px = 0;                    ///< Columns.
  int height_px = 0;                   ///< Rows.
  int stride_bytes = 0;                ///< Bytes from one row to the next (>= width_px).
};

/// One accepted shape.
struct Blob {
  double u_px = 0.0;       ///< Binary centroid (mean of the shape's pixel columns), px.
  double v_px = 0.0;       ///< Binary centroid row, px.
  double u_grey_px = 0.0;  ///< Grey-weighted centroid column, px.
  double v_grey_px = 0.0;  ///< Grey-weighted centroid row, px.
  int area_px = 0;         ///< Pixels in the shape.
  int peak_dn = 0;         ///< Brightest pixel of the shape, DN (after inversion).
  int u_min_px = 0;        ///< Bounding box, inclusive, px.
  int v_min_px = 0;
  int u_max_px = 0;
  int v_max_px = 0;
  int seed_u_px = 0;       ///< The seed (a pixel centred on a full cross).
  int seed_v_px = 0;
  bool tracked = false;    ///< Found in its tracking window (false: from a full search).
  /// Second central moments of the shape's pixel centres plus 1/12 (each pixel a unit square),
  /// px^2: for a filled ellipse of semi-axes a, b the eigenvalues are a^2/4, b^2/4.
  double mu20_px2 = 0.0;
  double mu11_px2 = 0.0;
  double mu02_px2 = 0.0;
  /// The grey centroid's support (the box grown by grey_margin_px) reaches the image border or
  /// a masked row: the blur tail beyond it is cut off, so the grey centroid is biased. Such a
  /// blob's centroids are the threshold-weighted one (the shape's own pixels, all inside).
  bool touches_border = false;
  /// The shape is not an imaged disc (an ellipse): its area against 4 pi sqrt(det M) (M the
  /// moments above) or its farthest pixel's Mahalanobis radius against the ellipse's edge is
  /// off by more than the tolerances; typically a glint or another light merged with it.
  bool not_disc = false;
  double ellipse_area_ratio = 1.0;  ///< area / (4 pi sqrt(det M)); 1 for a filled ellipse
  double ellipse_extent = 1.0;      ///< max over pixels of sqrt(d^T M^-1 d) / 2; ~1 for an ellipse
  /// |(m30 + m12, m21 + m03)| / (m20 + m02)^1.5 of the grey weights (kLocalBorderMean, blobs
  /// inside the border; else 0): 0 for a centrally symmetric disc image.
  double grey_skew = 0.0;
};

/// Capacity of a BlobSet (as the wire type's sequence<Blob, 16>).
constexpr int kMaxBlobs = 16;

/// The blobs of one image: fixed capacity, no allocation.
struct BlobSet {
  std::array<Blob, kMaxBlobs> blobs{};
  int count = 0;           ///< Valid entries of `blobs`.
  bool overflow = false;   ///< More than kMaxBlobs shapes were accepted; the extra ones dropped.
  bool tracking = false;   ///< The result came from tracking windows alone.
  bool fell_back = false;  ///< Tracking was tried, a blob was missing, a full search followed.
  bool scheduled_full = false;  ///< Tracking was possible; full_search_period asked for a full search.
  bool requested_full = false;  ///< Tracking was possible; RequestFullSearch() asked for a full search.
  int rejected_no_seed = 0;    ///< Shapes without a full cross (specks, thin glints).
  int rejected_area = 0;       ///< Shapes outside [min_area_px, max_area_px].
  int rejected_truncated = 0;  ///< Shapes reaching the image border or a masked row (their
                               ///< centroid would be biased).
  int rejected_too_large = 0;  ///< Shapes wider or taller than window_px (a reflection, a
                               ///< saturated area).
};

/// Finds light blobs in mono8 images. Built only through Create().
class BlobExtractor {
 public:
  /// Validates `config` (kInvalidConfig naming each bad field) and preallocates.
  static Expected<std::unique_ptr<BlobExtractor>> Create(const BlobExtractorConfig& config);

  /// Extracts the blobs of `image` into `out` (overwritten). Errors (kInvalidArgument, message
  /// naming the value): null data, zero size, a size other than the configured one, a stride
  /// smaller than the width. On error `out` is emptied and the tracking state is kept.
  /// Never throws, never allocates.
  Status Extract(const ImageView& image, BlobSet* out);

  /// Forgets the previous blobs: the next image gets a full search.
  void ResetTracking();
  /// The next image is searched in full (flagged requested_full), the tracking state kept: for
  /// a caller whose later stage found the tracked blobs wrong (the three sources' geometry does
  /// not fit the TOB, a merged blob), so that a glint holding a source's window loses it at once.
  void RequestFullSearch() { full_search_requested_ = true; }

  const BlobExtractorConfig& config() const { return config_; }

 private:
  explicit BlobExtractor(const BlobExtractorConfig& config);

  void FullSearch(const ImageView& img, BlobSet* out);
  bool TrackSearch(const ImageView& img, BlobSet* out);
  /// Scans rows [v0, v1) and columns [u0, u1) for shapes; calls `on_blob(const Blob&)` for each
  /// accepted one.
  template <typename OnBlob>
  void ScanRegion(const ImageView& img, int u0, int u1, int v0, int v1, BlobSet* stats, OnBlob&& on_blob);
  /// First "on" column in [u, u1) of row v, or u1.
  int NextOnInRow(const std::uint8_t* row, int u, int u1) const;
  /// Fills the shape containing (u, v); false when rejected (reason counted in `stats`).
  bool FillShape(const ImageView& img, int u, int v, BlobSet* stats, Blob* blob);
  void GreyCentroid(const ImageView& img, Blob* blob) const;
  /// Moments, ellipse ratio and extent, not_disc of an accepted shape (its pixels in pixels_).
  void ShapeMoments(int w, std::int64_t su, std::int64_t sv, std::int64_t suu, std::int64_t svv, std::int64_t suv,
                    int n, Blob* blob) const;
  void EstimateVelocityAfterFullSearch(const BlobSet& now);
  bool IsOn(const ImageView& img, int u, int v) const;
  void NextStamp();

  BlobExtractorConfig config_;
  int row_low_ = 0;   // first unmasked row
  int row_high_ = 0;  // one past the last unmasked row
  std::uint8_t on_level_ = 0;
  std::vector<std::uint16_t> visited_;   // stamp per pixel
  std::uint16_t stamp_ = 0;
  std::vector<std::int32_t> stack_;      // fill stack of pixel indices (one image's worth)
  std::vector<std::int32_t> pixels_;     // the current shape's pixels, in fill order
  BlobSet previous_{};                   // last image's blobs (for tracking)
  std::array<Blob, 2 * kMaxBlobs> pool_{};       // tracking candidates of the current image
  std::array<bool, 2 * kMaxBlobs> pool_used_{};
  std::array<double, kMaxBlobs * 2> velocity_{};  // per previous blob: du, dv per image, px
  bool has_velocity_ = false;
  int tracked_in_a_row_ = 0;  // images answered from the windows since the last full search
  bool full_search_requested_ = false;
};

}  // namespace hpt::blob_extractor
