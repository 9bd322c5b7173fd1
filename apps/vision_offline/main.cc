// hpt_vision_offline: the vision chain (blob extractor -> triangulator -> TOB tracker) on an image
// folder or a video file with a PSVS calibration file, no DDS. One CSV row per frame:
//   frame, time_s, status (full | position_only | lost), sources_seen,
//   c_g_{x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg}, c_p_{...}   (G and the tip P in C)
//   w_g_{...}, w_p_{...}                                           (in W; empty without flange poses)
//   sigma_{x,y,z}_mm                                               (1-sigma of G in C)
// A lost row leaves every pose field empty. A position_only row (two sources seen: G's position
// but no orientation) fills only c_g_{x,y,z}_mm, w_g_{x,y,z}_mm and sigma: its angles and both
// tips are left empty, since the tracker has no orientation to put there (it would give 0 and a
// tip equal to G, which a reader could take for a pose).
// In an image folder, a file that cannot be read or decoded, or is not a complex image of the
// calibration's size, is skipped with a warning naming it; the run goes on and the CSV is
// written without its row.
// Flange poses (optional) are a CSV with the header stamp_ns,x_mm,y_mm,z_mm,yaw_deg,pitch_deg,roll_deg
// (X_W_F as the paper's state vector, stamps on the image time line: frame index / rate for a
// folder, the video position for a video); the tracker interpolates them at each frame's time.
// Exit codes: 0 done, 2 bad command line or configuration, 3 unreadable input (a video frame, a
// folder or file that cannot be opened), 4 output error, 5 the CSV was written but image files of
// the folder were skipped (each named on stderr, their count in the last line).

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "hpt/blob_extractor/blob_extractor.h"
#include "hpt/blob_extractor/centroids.h"
#include "hpt/cli/command_line.h"
#include "hpt/core/config.h"
#include "hpt/core/state_vector.h"
#include "hpt/models/psvs_camera.h"
#include "hpt/psvs_grabber/frame_source.h"
#include "hpt/tob_tracker/tob_tracker.h"
#include "hpt/triangulator/triangulator.h"

namespace {

using hpt::Expected;
using hpt::ErrorCode;
using hpt::MakeError;

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "hpt_vision_offline: %s\n", message.c_str());
  return code;
}

template <typename T>
Expected<T> LoadOrDefault(const std::string& path) {
  if (path.empty()) return T{};
  return hpt::LoadConfig<T>(path);
}

// Reads the flange-pose CSV; errors name the file and the line.
hpt::Status LoadFlangePoses(const std::string& path, hpt::tob_tracker::TobTracker* tracker) {
  std::ifstream in(path);
  if (!in) return MakeError(ErrorCode::kNotFound, "flange pose file " + path + " cannot be opened");
  std::string line;
  int line_no = 0;
  int added = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#' || line.rfind("stamp_ns", 0) == 0) continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    long long stamp = 0;
    bool first = true;
    while (std::getline(ss, cell, ',')) {
      try {
        if (first) stamp = std::stoll(cell);
        else v.push_back(std::stod(cell));
      } catch (const std::exception&) {
        return MakeError(ErrorCode::kInvalidArgument, path + ":" + std::to_string(line_no) + ": '" + cell + "' is not a number");
      }
      first = false;
    }
    if (v.size() != 6) {
      return MakeError(ErrorCode::kInvalidArgument, path + ":" + std::to_string(line_no) + ": expected 7 columns, got " +
                                                        std::to_string(v.size() + 1));
    }
    if (!tracker->AddFlangePose(stamp, hpt::ToPose(hpt::StateVector::FromArray({v[0], v[1], v[2], v[3], v[4], v[5]})))) {
      return MakeError(ErrorCode::kInvalidArgument, path + ":" + std::to_string(line_no) + ": stamp " +
                                                        std::to_string(stamp) + " is not after the previous one");
    }
    ++added;
  }
  if (added == 0) return MakeError(ErrorCode::kInvalidArgument, "flange pose file " + path + " holds no poses");
  return hpt::Ok();
}

// The six fields of `s`, or with `position_only` its three positions and three empty angles.
void Append(std::string* row, const hpt::StateVector& s, bool position_only = false) {
  char buf[160];
  if (position_only) {
    std::snprintf(buf, sizeof(buf), ",%.4f,%.4f,%.4f,,,", s.x_mm, s.y_mm, s.z_mm);
  } else {
    std::snprintf(buf, sizeof(buf), ",%.4f,%.4f,%.4f,%.4f,%.4f,%.4f", s.x_mm, s.y_mm, s.z_mm, s.yaw_deg, s.pitch_deg,
                  s.roll_deg);
  }
  *row += buf;
}

constexpr const char* kEmptyState = ",,,,,,";

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"Runs the PSVS vision chain (blobs, eq. (4), eqs. (7)-(9)) on recorded complex images."};
  std::string input, calibration, output, flange_csv, extractor_cfg_path, triangulator_cfg_path, tracker_cfg_path;
  double rate_hz = 36.0;
  int max_frames = -1;
  app.add_option("--input", input, "image folder (sorted PNG/JPEG files) or video file")->required();
  app.add_option("--calibration", calibration, "PSVS calibration file (OpenCV FileStorage YAML)")->required();
  app.add_option("--output", output, "CSV file to write, one row per frame")->required();
  app.add_option("--flange-poses", flange_csv, "CSV of timestamped flange poses X_W_F (see the file header)");
  app.add_option("--extractor-config", extractor_cfg_path, "blob extractor config YAML (image size from the calibration)");
  app.add_option("--triangulator-config", triangulator_cfg_path, "triangulator config YAML (camera from the calibration)");
  app.add_option("--tracker-config", tracker_cfg_path, "TOB tracker config YAML: TOB model, hand-eye X_F_C, flange mode");
  app.add_option("--rate-hz", rate_hz, "frame rate of an image folder, Hz (its time line)")->check(hpt::cli::Positive());
  app.add_option("--max-frames", max_frames, "stop after this many frames (-1: all)");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  auto camera = hpt::models::LoadPsvsCalibration(calibration);
  if (!camera) return Fail(2, camera.error().ToString());
  auto ext_cfg = LoadOrDefault<hpt::blob_extractor::BlobExtractorConfig>(extractor_cfg_path);
  if (!ext_cfg) return Fail(2, ext_cfg.error().ToString());
  auto tri_cfg = LoadOrDefault<hpt::triangulator::TriangulatorConfig>(triangulator_cfg_path);
  if (!tri_cfg) return Fail(2, tri_cfg.error().ToString());
  auto trk_cfg = LoadOrDefault<hpt::tob_tracker::TobTrackerConfig>(tracker_cfg_path);
  if (!trk_cfg) return Fail(2, trk_cfg.error().ToString());
  // One calibration for every stage.
  ext_cfg->width_px = camera->image_width_px;
  ext_cfg->height_px = camera->image_height_px;
  tri_cfg->camera = *camera;
  trk_cfg->camera = *camera;
  trk_cfg->tob = tri_cfg->tob;
  if (!tracker_cfg_path.empty()) tri_cfg->tob = trk_cfg->tob;

  auto extractor = hpt::blob_extractor::BlobExtractor::Create(*ext_cfg);
  if (!extractor) return Fail(2, extractor.error().ToString());
  auto tri = hpt::triangulator::Triangulator::Create(*tri_cfg);
  if (!tri) return Fail(2, tri.error().ToString());
  auto tracker = hpt::tob_tracker::TobTracker::Create(*trk_cfg);
  if (!tracker) return Fail(2, tracker.error().ToString());
  const bool world = !flange_csv.empty();
  if (world) {
    if (auto s = LoadFlangePoses(flange_csv, &*tracker); !s) return Fail(2, s.error().ToString());
  }

  std::error_code ec;
  if (!std::filesystem::exists(input, ec)) return Fail(3, "input " + input + " does not exist (an image folder or a video file)");
  const bool folder = std::filesystem::is_directory(input, ec);
  auto source = folder ? hpt::psvs_grabber::OpenImageFolder(input, rate_hz) : hpt::psvs_grabber::OpenVideoFile(input);
  if (!source) return Fail(3, source.error().ToString());

  std::string csv = "frame,time_s,status,sources_seen";
  for (const char* frame : {"c_g", "c_p", "w_g", "w_p"})
    for (const char* f : {"x_mm", "y_mm", "z_mm", "yaw_deg", "pitch_deg", "roll_deg"}) csv += std::string(",") + frame + "_" + f;
  csv += ",sigma_x_mm,sigma_y_mm,sigma_z_mm\n";
  int frames = 0, full = 0, skipped = 0;
  // A folder's bad file is skipped (the folder source reads the next file on the next call); a
  // video's bad frame ends the run.
  const auto skip = [&](const hpt::Error& e) {
    std::fprintf(stderr, "hpt_vision_offline: warning: skipped %s\n", e.ToString().c_str());
    ++skipped;
  };
  hpt::blob_extractor::BlobSet blobs;
  while (max_frames < 0 || frames < max_frames) {
    auto next = (*source)->Next();
    if (!next && folder) {
      skip(next.error());
      continue;
    }
    if (!next) return Fail(3, next.error().ToString());
    if (!*next) break;
    const hpt::psvs_grabber::Frame& frame = **next;
    if (auto s = hpt::psvs_grabber::CheckComplexImage(frame.image, camera->image_width_px, camera->image_height_px,
                                                       frame.origin);
        !s) {
      if (!folder) return Fail(3, s.error().ToString());
      skip(s.error());
      continue;
    }
    const hpt::blob_extractor::ImageView view{frame.image.ptr<std::uint8_t>(0), frame.image.cols, frame.image.rows,
                                              static_cast<int>(frame.image.step[0])};
    if (auto s = (*extractor)->Extract(view, &blobs); !s) return Fail(3, frame.origin + ": " + s.error().ToString());
    std::vector<hpt::triangulator::BlobCentroid> centroids;
    hpt::blob_extractor::ToCentroids(blobs, &centroids);
    const auto points = tri->Process(centroids);
    std::vector<hpt::tob_tracker::PointObservation> obs;
    for (const auto& p : points.points) obs.push_back({p.p_C_mm, p.cov_mm2, p.rectified, p.sigma_scale});
    const auto est = tracker->Process(frame.stamp_ns, obs);
    const char* status = est.status == hpt::tob_tracker::TobStatus::kFull           ? "full"
                         : est.status == hpt::tob_tracker::TobStatus::kPositionOnly ? "position_only"
                                                                                     : "lost";
    char head[96];
    std::snprintf(head, sizeof(head), "%lld,%.6f,%s,%d", static_cast<long long>(frame.index),
                  hpt::NsToSeconds(frame.stamp_ns), status, est.sources_seen);
    std::string row = head;
    if (est.status == hpt::tob_tracker::TobStatus::kLost) {
      row += ",,,,,,,,,,,,,,,,,,,,,,,,,,,";
    } else {
      const bool position_only = est.status == hpt::tob_tracker::TobStatus::kPositionOnly;
      Append(&row, est.c_g, position_only);
      if (position_only) row += kEmptyState;
      else Append(&row, est.c_p);
      if (world && est.world_valid) {
        Append(&row, est.w_g, position_only);
        if (position_only) row += kEmptyState;
        else Append(&row, est.w_p);
      } else {
        row += std::string(kEmptyState) + kEmptyState;
      }
      char sig[96];
      std::snprintf(sig, sizeof(sig), ",%.5f,%.5f,%.5f", est.position_sigma_mm.x(), est.position_sigma_mm.y(),
                    est.position_sigma_mm.z());
      row += sig;
    }
    csv += row + "\n";
    ++frames;
    if (est.status == hpt::tob_tracker::TobStatus::kFull) ++full;
  }
  if (auto s = hpt::WriteFileAtomically(output, csv); !s) return Fail(4, s.error().ToString());
  std::fprintf(stderr, "hpt_vision_offline: %d frames from %s, %d with a full TOB pose, written to %s\n", frames,
               (*source)->Describe().c_str(), full, output.c_str());
  if (skipped > 0) {
    std::fprintf(stderr, "hpt_vision_offline: %d image file%s skipped (named above)\n", skipped, skipped == 1 ? "" : "s");
    return 5;
  }
  return 0;
}
