#include "path_job.h"

#include <algorithm>
#include <cstdio>

#include "hpt/core/pose.h"
#include "hpt/core/state_vector.h"

namespace hpt::apps {

Expected<seam::WeldJobFile> MakePathJob(const path_store::Path& path, const PathJobRequest& request,
                                        std::vector<std::string>* lines) {
  const auto say = [&](const std::string& s) {
    if (lines) lines->push_back(s);
  };
  seam::WeldJobFile file;
  HPT_ASSIGN_OR_RETURN(const std::string sha, seam::Sha256OfFile(request.path_file));
  file.source = {request.path_file, sha};
  file.of = request.of;
  for (const auto& c : request.calibration) {
    HPT_ASSIGN_OR_RETURN(const std::string h, seam::Sha256OfFile(c));
    file.calibration.push_back({c, h});
  }
  file.tolerance_mm = request.seam.tolerance_mm;
  file.config = request.job;
  const int segments = std::max(1, path_store::SegmentCount(path));
  if (request.segment > segments) {
    return Unexpected(MakeError(ErrorCode::kInvalidArgument, "--segment " + std::to_string(request.segment) + ": " +
                                                                 request.path_file + " has segments 1-" +
                                                                 std::to_string(segments)));
  }
  for (int seg = 0; seg < segments; ++seg) {
    if (request.segment > 0 && seg + 1 != request.segment) continue;
    std::vector<seam::TaughtPose> poses;
    std::vector<Eigen::Vector3d> xyz;
    for (const auto& q : path.points) {
      if (q.segment != seg) continue;
      const Pose X = ToPose(q.w);
      poses.push_back({X.translation(), X.rotation(), q.time_s});
      xyz.push_back(X.translation());
    }
    const std::string name = request.path_file + " segment " + std::to_string(seg + 1);
    if (poses.size() < 2) {
      say(name + ": " + std::to_string(poses.size()) + " point, no job");
      continue;
    }
    auto fitted = seam::FitSeam(xyz, request.seam);
    if (!fitted) return Unexpected(MakeError(fitted.error().code, name + ": " + fitted.error().message));
    auto j = seam::BuildWeldJob(poses, *fitted, request.job, request.seam.tolerance_mm);
    if (!j) return Unexpected(MakeError(j.error().code, name + ": " + j.error().message));
    // The path's breaks after this segment.
    const int job_index = static_cast<int>(file.segments.size());
    for (const auto& b : path.breaks) {
      if (b.before_index > 0 && path.points[static_cast<std::size_t>(b.before_index - 1)].segment == seg) {
        file.breaks.push_back({job_index, std::string(path_store::BreakReasonName(b.reason)), b.start_time_s, b.end_time_s});
      }
    }
    double top = 0.0;
    for (const auto& w : j->points) top = std::max(top, w.speed_mm_s);
    char b[256];
    std::snprintf(b, sizeof b, ": %zu taught points -> %zu job points on %zu primitive%s, %.3f mm in %.2f s (top speed %.2f mm/s)",
                  poses.size(), j->points.size(), j->seam.primitives.size(), j->seam.primitives.size() == 1 ? "" : "s",
                  j->length_mm, j->duration_s, top);
    say(name + b);
    file.segments.push_back({seg, std::move(*j)});
  }
  if (file.segments.empty()) {
    return Unexpected(MakeError(ErrorCode::kInvalidArgument, request.path_file + ": no segment of at least 2 points"));
  }
  return file;
}

}  // namespace hpt::apps
