#pragma once
/// @file
/// The weld job file of a taught path (seam/weld_job_file.h), as `hpt_path_tool job` makes it
/// and hpt_demo writes it next to the taught path: per taught segment, the seam fitted to its
/// positions (seam/seam.h) and the job built on it (seam/weld_job.h), the breaks after each
/// segment, and the SHA-256 of the path file and of each calibration file.

#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/path_store/path.h"
#include "hpt/seam/seam.h"
#include "hpt/seam/weld_job.h"
#include "hpt/seam/weld_job_file.h"

namespace hpt::apps {

/// What to make the job of and with.
struct PathJobRequest {
  std::string path_file;                 ///< the taught path file `path` was read from
  std::string of = "P";                  ///< the frame it holds: "G" or "P" (a path file does not say)
  std::vector<std::string> calibration;  ///< the calibration files used (their checksums go in)
  seam::SeamConfig seam;
  seam::WeldJobConfig job;
  int segment = 0;                       ///< only this taught segment (1-based); 0: all
};

/// The job file of `path`. `lines` (if set) gets one line per segment: what was made, or why a
/// segment was left out (fewer than 2 points). Errors: kNotFound naming a file that cannot be
/// read for its checksum; kInvalidArgument for a `segment` beyond the path's segments or a path
/// without a segment of 2 points; the seam fit's and the job's own errors, naming the segment.
Expected<seam::WeldJobFile> MakePathJob(const path_store::Path& path, const PathJobRequest& request,
                                        std::vector<std::string>* lines = nullptr);

}  // namespace hpt::apps
