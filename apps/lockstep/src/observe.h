#pragma once
// What the lockstep harness and its recording mode share: one calibration for every stage, and
// the vision chain of one image (live, and over a recording):
// blobs (blob_extractor), their stereo pairs triangulated in C (eq. 4), as the tracker's point
// observations (p_C in mm with its covariance in mm^2). No blobs found: no observations. When
// tracked blobs do not triangulate to a TOB the extractor searches the next image in full.

#include <vector>

#include "hpt/blob_extractor/blob_extractor.h"
#include "hpt/blob_extractor/centroids.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"

namespace hpt::lockstep::internal {

/// Gives every stage the twin's one calibration (camera, TOB, X_F_C, image size), as the live
/// client does. `C` is any config with twin, triangulator, tracker and blobs members.
template <typename C>
void ShareTwinCalibration(C* c) {
  c->triangulator.camera = c->twin.camera;
  c->triangulator.tob = c->twin.tob;
  c->tracker.camera = c->twin.camera;
  c->tracker.tob = c->twin.tob;
  c->tracker.x_f_c_mm = c->twin.x_f_c_mm;
  c->tracker.x_f_c_ypr_deg = c->twin.x_f_c_ypr_deg;
  c->blobs.width_px = c->twin.camera.image_width_px;
  c->blobs.height_px = c->twin.camera.image_height_px;
}

/// `blobs` and `centroids` are the caller's scratch buffers, reused from image to image.
inline std::vector<tob_tracker::PointObservation> ObservePoints(blob_extractor::BlobExtractor& extractor,
                                                                const triangulator::Triangulator& tri,
                                                                const blob_extractor::ImageView& view,
                                                                blob_extractor::BlobSet* blobs,
                                                                std::vector<triangulator::BlobCentroid>* centroids) {
  std::vector<tob_tracker::PointObservation> points;
  if (!extractor.Extract(view, blobs).has_value()) return points;
  blob_extractor::ToCentroids(*blobs, centroids);
  const triangulator::TriangulationResult r = tri.Process(*centroids);
  // The tracked blobs do not make the TOB (a glint holds a source's window, a merged blob, a
  // triangle off the model): search the next image in full.
  if (blobs->tracking && (r.points.size() < 3 || r.merged_pairs > 0 || r.side_rms_mm > tri.config().side_tolerance_mm))
    extractor.RequestFullSearch();
  for (const auto& sp : r.points) {
    tob_tracker::PointObservation o;
    o.p_C_mm = sp.p_C_mm;
    o.cov_mm2 = sp.cov_mm2;
    o.rectified = sp.rectified;
    o.sigma_scale = sp.sigma_scale;
    points.push_back(o);
  }
  return points;
}

}  // namespace hpt::lockstep::internal
