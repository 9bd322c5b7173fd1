#include "hpt/blob_extractor/blob_extractor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace hpt::blob_extractor {
namespace {

// Grey value after the optional inversion.
inline int Grey(std::uint8_t g, bool invert) { return invert ? 255 - g : g; }

constexpr double kPi = 3.14159265358979323846;

}  // namespace

Expected<std::unique_ptr<BlobExtractor>> BlobExtractor::Create(const BlobExtractorConfig& config) {
  HPT_TRY(config.Validate());
  return std::unique_ptr<BlobExtractor>(new BlobExtractor(config));
}

BlobExtractor::BlobExtractor(const BlobExtractorConfig& config)
    : config_(config),
      row_low_(config.mask_row_low_px),
      row_high_(config.height_px - config.mask_row_high_px),
      // With inversion "on" means 255 - g >= T, i.e. g <= 255 - T.
      on_level_(static_cast<std::uint8_t>(config.invert ? 255 - config.threshold_dn : config.threshold_dn)),
      visited_(static_cast<std::size_t>(config.width_px) * static_cast<std::size_t>(config.height_px), 0),
      stack_(static_cast<std::size_t>(config.width_px) * static_cast<std::size_t>(config.height_px)),
      pixels_(static_cast<std::size_t>(config.width_px) * static_cast<std::size_t>(config.height_px)) {}

void BlobExtractor::ResetTracking() {
  previous_.count = 0;
  has_velocity_ = false;
  tracked_in_a_row_ = 0;
}

void BlobExtractor::NextStamp() {
  if (stamp_ == std::numeric_limits<std::uint16_t>::max()) {
    // Wrap: every 65535 images the map is cleared once, so old stamps never alias.
    std::fill(visited_.begin(), visited_.end(), std::uint16_t{0});
    stamp_ = 0;
  }
  ++stamp_;
}

bool BlobExtractor::IsOn(const ImageView& img, int u, int v) const {
  if (u < 0 || u >= img.width_px || v < row_low_ || v >= row_high_) return false;
  const std::uint8_t g = img.data[static_cast<std::ptrdiff_t>(v) * img.stride_bytes + u];
  return config_.invert ? g <= on_level_ : g >= on_level_;
}

int BlobExtractor::NextOnInRow(const std::uint8_t* row, int u, int u1) const {
#if defined(__SSE2__)
  // 16 pixels per step: x >= T  <=>  max(x, T) == x;  x <= L  <=>  min(x, L) == x.
  const __m128i level = _mm_set1_epi8(static_cast<char>(on_level_));
  for (; u + 16 <= u1; u += 16) {
    const __m128i x = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + u));
    const __m128i bound = config_.invert ? _mm_min_epu8(x, level) : _mm_max_epu8(x, level);
    const int mask = _mm_movemask_epi8(_mm_cmpeq_epi8(bound, x));
    if (mask != 0) return u + __builtin_ctz(static_cast<unsigned>(mask));
  }
#endif
  for (; u < u1; ++u) {
    if (config_.invert ? row[u] <= on_level_ : row[u] >= on_level_) return u;
  }
  return u1;
}

bool BlobExtractor::FillShape(const ImageView& img, int u_start, int v_start, BlobSet* stats, Blob* blob) {
  const int w = img.width_px;
  const int h = CrossHalf(config_.cross);
  const bool invert = config_.invert;
  const int level = config_.threshold_dn;

  std::int64_t n = 0, su = 0, sv = 0, suu = 0, svv = 0, suv = 0;
  double sw = 0.0, swu = 0.0, swv = 0.0;
  int peak = 0, umin = u_start, umax = u_start, vmin = v_start, vmax = v_start;
  bool truncated = false, seeded = false;
  int seed_u = 0, seed_v = 0;

  std::size_t top = 0;
  const std::int32_t start = v_start * w + u_start;
  visited_[static_cast<std::size_t>(start)] = stamp_;
  stack_[top++] = start;
  while (top > 0) {
    const std::int32_t p = stack_[--top];
    const int v = p / w, u = p - v * w;
    const int g = Grey(img.data[static_cast<std::ptrdiff_t>(v) * img.stride_bytes + u], invert);
    pixels_[static_cast<std::size_t>(n)] = p;
    ++n;
    su += u;
    sv += v;
    suu += static_cast<std::int64_t>(u) * u;
    svv += static_cast<std::int64_t>(v) * v;
    suv += static_cast<std::int64_t>(u) * v;
    // Grey weights for GreyBackground::kThreshold: w = g - T >= 0 on the shape.
    const double wgt = static_cast<double>(g - level);
    sw += wgt;
    swu += wgt * u;
    swv += wgt * v;
    peak = std::max(peak, g);
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
    if (!seeded) {
      // The cross template of Figure 6, evaluated only on the shape's own pixels.
      bool full = true;
      for (int k = 1; k <= h && full; ++k) {
        full = IsOn(img, u - k, v) && IsOn(img, u + k, v) && IsOn(img, u, v - k) && IsOn(img, u, v + k);
      }
      if (full) {
        seeded = true;
        seed_u = u;
        seed_v = v;
      }
    }
    // 4-connected neighbours.
    const int nu[4] = {u - 1, u + 1, u, u};
    const int nv[4] = {v, v, v - 1, v + 1};
    for (int k = 0; k < 4; ++k) {
      const int a = nu[k], b = nv[k];
      if (a < 0 || a >= w || b < row_low_ || b >= row_high_) {
        truncated = true;  // the shape touches the image border or a masked row
        continue;
      }
      if (!IsOn(img, a, b)) continue;
      const std::int32_t q = b * w + a;
      if (visited_[static_cast<std::size_t>(q)] == stamp_) continue;
      visited_[static_cast<std::size_t>(q)] = stamp_;
      stack_[top++] = q;
    }
  }

  if (!seeded) {
    ++stats->rejected_no_seed;
    return false;
  }
  if (truncated) {
    ++stats->rejected_truncated;
    return false;
  }
  // The propagation window holds the shape wherever the scan first met it: the test is the
  // shape's extent, so it does not depend on the row phase. A shape too large for it was still
  // filled to its end, so no remnant of it is taken for a blob later.
  if (umax - umin + 1 > config_.window_px || vmax - vmin + 1 > config_.window_px) {
    ++stats->rejected_too_large;
    return false;
  }
  if (n < config_.min_area_px || n > config_.max_area_px) {
    ++stats->rejected_area;
    return false;
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  blob->u_px = static_cast<double>(su) * inv_n;
  blob->v_px = static_cast<double>(sv) * inv_n;
  blob->area_px = static_cast<int>(n);
  blob->peak_dn = peak;
  blob->u_min_px = umin;
  blob->u_max_px = umax;
  blob->v_min_px = vmin;
  blob->v_max_px = vmax;
  blob->seed_u_px = seed_u;
  blob->seed_v_px = seed_v;
  blob->tracked = false;
  ShapeMoments(w, su, sv, suu, svv, suv, static_cast<int>(n), blob);
  const int m = config_.grey_margin_px;
  blob->touches_border = umin - m < 0 || umax + m > w - 1 || vmin - m < row_low_ || vmax + m > row_high_ - 1;
  if (sw > 0.0 && (config_.grey_background == GreyBackground::kThreshold || blob->touches_border)) {
    // A border-cut support: the shape's own pixels (all inside the image), weighted by g - T.
    blob->u_grey_px = swu / sw;
    blob->v_grey_px = swv / sw;
  } else {
    blob->u_grey_px = blob->u_px;
    blob->v_grey_px = blob->v_px;
    if (config_.grey_background == GreyBackground::kLocalBorderMean) GreyCentroid(img, blob);
  }
  if (blob->grey_skew > config_.disc_skew_tolerance) blob->not_disc = true;
  return true;
}

void BlobExtractor::ShapeMoments(int w, std::int64_t su, std::int64_t sv, std::int64_t suu, std::int64_t svv,
                                 std::int64_t suv, int n, Blob* blob) const {
  // Central moments of the pixel centres, plus 1/12 for each pixel's own extent: a filled
  // ellipse of semi-axes a, b has eigenvalues a^2/4, b^2/4 and area pi a b = 4 pi sqrt(det M).
  const double nd = static_cast<double>(n);
  const double mu = static_cast<double>(su) / nd, mv = static_cast<double>(sv) / nd;
  const double m20 = static_cast<double>(suu) / nd - mu * mu + 1.0 / 12.0;
  const double m02 = static_cast<double>(svv) / nd - mv * mv + 1.0 / 12.0;
  const double m11 = static_cast<double>(suv) / nd - mu * mv;
  blob->mu20_px2 = m20;
  blob->mu02_px2 = m02;
  blob->mu11_px2 = m11;
  const double det = m20 * m02 - m11 * m11;
  if (!(det > 0.0)) {
    blob->ellipse_area_ratio = 0.0;
    blob->ellipse_extent = std::numeric_limits<double>::infinity();
    blob->not_disc = true;
    return;
  }
  blob->ellipse_area_ratio = nd / (4.0 * kPi * std::sqrt(det));
  // The farthest pixel centre in the Mahalanobis metric of M; the ellipse's edge is at 2. A
  // pixel centre on the edge of a discretised ellipse lies up to half a pixel inside it, so the
  // extent of an imaged disc is slightly below 1.
  const double i20 = m02 / det, i02 = m20 / det, i11 = -m11 / det;
  double d2max = 0.0;
  for (int k = 0; k < n; ++k) {
    const std::int32_t p = pixels_[static_cast<std::size_t>(k)];
    const int v = p / w, u = p - v * w;
    const double du = u - mu, dv = v - mv;
    d2max = std::max(d2max, i20 * du * du + 2.0 * i11 * du * dv + i02 * dv * dv);
  }
  blob->ellipse_extent = std::sqrt(d2max) / 2.0;
  blob->not_disc = std::abs(blob->ellipse_area_ratio - 1.0) > config_.disc_area_tolerance ||
                   blob->ellipse_extent > config_.disc_extent_tolerance;
}

void BlobExtractor::GreyCentroid(const ImageView& img, Blob* blob) const {
  // GreyBackground::kLocalBorderMean: b = mean of the grown box's border pixels + floor.
  const int m = config_.grey_margin_px;
  const int u0 = std::max(0, blob->u_min_px - m), u1 = std::min(img.width_px - 1, blob->u_max_px + m);
  const int v0 = std::max(row_low_, blob->v_min_px - m), v1 = std::min(row_high_ - 1, blob->v_max_px + m);
  const bool invert = config_.invert;
  auto at = [&](int u, int v) {
    return Grey(img.data[static_cast<std::ptrdiff_t>(v) * img.stride_bytes + u], invert);
  };
  double border = 0.0;
  int count = 0;
  for (int u = u0; u <= u1; ++u) {
    border += at(u, v0) + at(u, v1);
    count += 2;
  }
  for (int v = v0 + 1; v < v1; ++v) {
    border += at(u0, v) + at(u1, v);
    count += 2;
  }
  const double b = border / count + config_.grey_floor_dn;
  // Weighted moments up to the third, about the box's corner (small numbers).
  double sw = 0.0, swu = 0.0, swv = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0, sxxx = 0.0, sxxy = 0.0, sxyy = 0.0,
         syyy = 0.0;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const double wgt = at(u, v) - b;
      if (wgt <= 0.0) continue;
      const double x = u - u0, y = v - v0;
      sw += wgt;
      swu += wgt * u;
      swv += wgt * v;
      sx += wgt * x;
      sy += wgt * y;
      sxx += wgt * x * x;
      sxy += wgt * x * y;
      syy += wgt * y * y;
      sxxx += wgt * x * x * x;
      sxxy += wgt * x * x * y;
      sxyy += wgt * x * y * y;
      syyy += wgt * y * y * y;
    }
  }
  if (sw > 0.0) {
    const double mx = sx / sw, my = sy / sw;
    blob->u_grey_px = swu / sw;  // absolute sums, as the centroid always was
    blob->v_grey_px = swv / sw;
    // Skewness of the grey distribution: an imaged disc (an ellipse, blurred) is centrally
    // symmetric, so its third central moments vanish; a glint at distance R from the centre
    // with a fraction f of the flux adds about f R^3 along its direction.
    const double c20 = sxx / sw - mx * mx, c02 = syy / sw - my * my, c11 = sxy / sw - mx * my;
    const double c30 = sxxx / sw - 3.0 * mx * sxx / sw + 2.0 * mx * mx * mx;
    const double c03 = syyy / sw - 3.0 * my * syy / sw + 2.0 * my * my * my;
    const double c21 = sxxy / sw - 2.0 * mx * sxy / sw - my * sxx / sw + 2.0 * mx * mx * my;
    const double c12 = sxyy / sw - 2.0 * my * sxy / sw - mx * syy / sw + 2.0 * mx * my * my;
    (void)c11;
    const double spread = c20 + c02;
    if (spread > 0.0) blob->grey_skew = std::hypot(c30 + c12, c21 + c03) / (spread * std::sqrt(spread));
  }
}

template <typename OnBlob>
void BlobExtractor::ScanRegion(const ImageView& img, int u0, int u1, int v0, int v1, BlobSet* stats,
                               OnBlob&& on_blob) {
  u0 = std::max(u0, 0);
  u1 = std::min(u1, img.width_px);
  v0 = std::max(v0, row_low_);
  v1 = std::min(v1, row_high_);
  if (u0 >= u1 || v0 >= v1) return;
  // A seed's vertical arm spans 2h+1 on rows, so scanning every (2h+1)-th row meets every
  // seeded shape.
  const int step = 2 * CrossHalf(config_.cross) + 1;
  const int w = img.width_px;
  for (int v = v0 + CrossHalf(config_.cross); v < v1 + step - 1; v += step) {
    const int vr = std::min(v, v1 - 1);
    const std::uint8_t* row = img.data + static_cast<std::ptrdiff_t>(vr) * img.stride_bytes;
    const std::uint16_t* vis = visited_.data() + static_cast<std::ptrdiff_t>(vr) * w;
    for (int u = NextOnInRow(row, u0, u1); u < u1; u = NextOnInRow(row, u + 1, u1)) {
      if (vis[u] == stamp_) continue;
      Blob blob;
      if (FillShape(img, u, vr, stats, &blob)) on_blob(blob);
    }
    if (vr == v1 - 1) break;
  }
}

void BlobExtractor::FullSearch(const ImageView& img, BlobSet* out) {
  ScanRegion(img, 0, img.width_px, 0, img.height_px, out, [out](const Blob& b) {
    if (out->count < kMaxBlobs) {
      out->blobs[static_cast<std::size_t>(out->count++)] = b;
    } else {
      out->overflow = true;
    }
  });
}

bool BlobExtractor::TrackSearch(const ImageView& img, BlobSet* out) {
  int pool_count = 0;
  pool_used_.fill(false);
  for (int i = 0; i < previous_.count; ++i) {
    const Blob& last = previous_.blobs[static_cast<std::size_t>(i)];
    double pu = last.u_px, pv = last.v_px;
    if (config_.predict_velocity && has_velocity_) {
      pu += velocity_[static_cast<std::size_t>(2 * i)];
      pv += velocity_[static_cast<std::size_t>(2 * i + 1)];
    }
    const int hu = config_.track_margin_px + (last.u_max_px - last.u_min_px) / 2 + 1;
    const int hv = config_.track_margin_px + (last.v_max_px - last.v_min_px) / 2 + 1;
    const int cu = static_cast<int>(std::lround(pu)), cv = static_cast<int>(std::lround(pv));
    ScanRegion(img, cu - hu, cu + hu + 1, cv - hv, cv + hv + 1, out, [&](const Blob& b) {
      if (pool_count < static_cast<int>(pool_.size())) pool_[static_cast<std::size_t>(pool_count++)] = b;
    });
    // The nearest unused candidate whose centre lies in this window (candidates found by earlier
    // windows count too: neighbouring windows may overlap).
    int best = -1;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (int k = 0; k < pool_count; ++k) {
      const Blob& c = pool_[static_cast<std::size_t>(k)];
      if (pool_used_[static_cast<std::size_t>(k)]) continue;
      if (std::abs(c.u_px - pu) > hu || std::abs(c.v_px - pv) > hv) continue;
      const double d2 = (c.u_px - pu) * (c.u_px - pu) + (c.v_px - pv) * (c.v_px - pv);
      if (d2 < best_d2) {
        best_d2 = d2;
        best = k;
      }
    }
    if (best < 0) return false;  // an expected blob is missing
    pool_used_[static_cast<std::size_t>(best)] = true;
    Blob b = pool_[static_cast<std::size_t>(best)];
    b.tracked = true;
    out->blobs[static_cast<std::size_t>(out->count++)] = b;
  }
  return true;
}

void BlobExtractor::EstimateVelocityAfterFullSearch(const BlobSet& now) {
  // A full search loses the blobs' identities. When the previous image had as many blobs, each
  // new blob is paired with its nearest previous one; if the pairing is one-to-one the
  // displacements become the velocities, so that a fast motion that outran the tracking windows
  // is predicted in the next image.
  has_velocity_ = false;
  if (previous_.count != now.count || now.count == 0) return;
  std::array<bool, kMaxBlobs> taken{};
  for (int i = 0; i < now.count; ++i) {
    const Blob& b = now.blobs[static_cast<std::size_t>(i)];
    int best = -1;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (int k = 0; k < previous_.count; ++k) {
      const Blob& p = previous_.blobs[static_cast<std::size_t>(k)];
      const double d2 = (b.u_px - p.u_px) * (b.u_px - p.u_px) + (b.v_px - p.v_px) * (b.v_px - p.v_px);
      if (d2 < best_d2) {
        best_d2 = d2;
        best = k;
      }
    }
    if (best < 0 || taken[static_cast<std::size_t>(best)]) return;  // ambiguous: no velocity
    taken[static_cast<std::size_t>(best)] = true;
    const Blob& p = previous_.blobs[static_cast<std::size_t>(best)];
    velocity_[2 * static_cast<std::size_t>(i)] = b.u_px - p.u_px;
    velocity_[2 * static_cast<std::size_t>(i) + 1] = b.v_px - p.v_px;
  }
  has_velocity_ = true;
}

Status BlobExtractor::Extract(const ImageView& image, BlobSet* out) {
  *out = BlobSet{};
  if (image.data == nullptr) {
    return MakeError(ErrorCode::kInvalidArgument, "blob extractor: image data is null (empty frame)");
  }
  if (image.width_px <= 0 || image.height_px <= 0) {
    return MakeError(ErrorCode::kInvalidArgument, "blob extractor: image is empty (" +
                                                      std::to_string(image.width_px) + "x" +
                                                      std::to_string(image.height_px) + ")");
  }
  if (image.width_px != config_.width_px || image.height_px != config_.height_px) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "blob extractor: image is " + std::to_string(image.width_px) + "x" +
                         std::to_string(image.height_px) + " but width_px x height_px is configured as " +
                         std::to_string(config_.width_px) + "x" + std::to_string(config_.height_px));
  }
  if (image.stride_bytes < image.width_px) {
    return MakeError(ErrorCode::kInvalidArgument, "blob extractor: stride_bytes " +
                                                      std::to_string(image.stride_bytes) +
                                                      " is smaller than the width " +
                                                      std::to_string(image.width_px));
  }

  NextStamp();
  bool tracked = false;
  const bool can_track = config_.tracking && previous_.count >= config_.expected_blobs;
  const bool scheduled = can_track && config_.full_search_period > 0 &&
                         tracked_in_a_row_ + 1 >= config_.full_search_period;
  const bool requested = can_track && full_search_requested_;
  full_search_requested_ = false;
  if (can_track && !scheduled && !requested) {
    tracked = TrackSearch(image, out);
    if (!tracked) {
      *out = BlobSet{};
      out->fell_back = true;
      NextStamp();
    }
  }
  if (tracked) {
    ++tracked_in_a_row_;
    out->tracking = true;
    for (int i = 0; i < out->count; ++i) {
      const auto k = static_cast<std::size_t>(i);
      velocity_[2 * k] = out->blobs[k].u_px - previous_.blobs[k].u_px;
      velocity_[2 * k + 1] = out->blobs[k].v_px - previous_.blobs[k].v_px;
    }
    has_velocity_ = true;
  } else {
    tracked_in_a_row_ = 0;
    out->scheduled_full = scheduled;
    out->requested_full = requested && !scheduled;
    FullSearch(image, out);
    EstimateVelocityAfterFullSearch(*out);
  }
  previous_ = *out;
  return Ok();
}

}  // namespace hpt::blob_extractor
