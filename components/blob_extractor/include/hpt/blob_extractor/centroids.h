#pragma once
/// @file
/// The blob extractor's blobs as the triangulator's input (header only; the consumer links
/// hpt::triangulator too): centroids, area, moments and the two flags, in sensor pixels.

#include <vector>

#include "hpt/blob_extractor/blob_extractor.h"
#include "hpt/triangulator/triangulator.h"

namespace hpt::blob_extractor {

/// One blob as a triangulator::BlobCentroid (every field copied, units unchanged).
inline triangulator::BlobCentroid ToCentroid(const Blob& b) {
  triangulator::BlobCentroid c;
  c.u_px = b.u_px;
  c.v_px = b.v_px;
  c.area_px = static_cast<double>(b.area_px);
  c.u_grey_px = b.u_grey_px;
  c.v_grey_px = b.v_grey_px;
  c.mu20_px2 = b.mu20_px2;
  c.mu11_px2 = b.mu11_px2;
  c.mu02_px2 = b.mu02_px2;
  c.touches_border = b.touches_border;
  c.not_disc = b.not_disc;
  return c;
}

/// The valid blobs of `set` into `out` (cleared first; reserve it to avoid allocation).
inline void ToCentroids(const BlobSet& set, std::vector<triangulator::BlobCentroid>* out) {
  out->clear();
  for (int i = 0; i < set.count; ++i) out->push_back(ToCentroid(set.blobs[static_cast<std::size_t>(i)]));
}

}  // namespace hpt::blob_extractor
