#include "hpt/calib/camera_tool.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <opencv2/imgcodecs.hpp>

#include "hpt/calib/tool_io.h"

namespace hpt::calib {
namespace {

constexpr CornerDetector kConcreteDetectors[3] = {CornerDetector::kTemplate, CornerDetector::kOpenCv,
                                                  CornerDetector::kOpenCvSectorBased};

// The report's detector line: how many boards each detector found and, with kAuto, the images on
// which the template detector found none and a fallback did.
std::string DetectorLine(const CameraToolOptions& options, const CameraToolReport& report) {
  std::string line = "  boards found by";
  bool first = true;
  for (const CornerDetector d : kConcreteDetectors) {
    if (options.detector != CornerDetector::kAuto && d != options.detector) continue;
    const auto n = std::count(report.used_detectors.begin(), report.used_detectors.end(), d);
    line += std::string(first ? " " : ", ") + CornerDetectorName(d) + " " + std::to_string(n);
    first = false;
  }
  std::vector<std::string> fallback;
  for (size_t i = 0; i < report.used.size(); ++i) {
    if (report.used_detectors[i] != CornerDetector::kTemplate) {
      fallback.push_back(report.used[i] + " (" + CornerDetectorName(report.used_detectors[i]) + ")");
    }
  }
  if (options.detector == CornerDetector::kAuto && !fallback.empty()) {
    constexpr size_t kListed = 4;
    line += "; template found no board in " + std::to_string(fallback.size()) + ": ";
    for (size_t i = 0; i < std::min(kListed, fallback.size()); ++i) line += (i > 0 ? ", " : "") + fallback[i];
    if (fallback.size() > kListed) line += ", ... (" + std::to_string(fallback.size() - kListed) + " more)";
  }
  return line + "\n";
}

cv::Mat CameraMatrix(const PinholeCamera& c) {
  cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx_px, c.skew_px, c.cx_px, 0.0, c.fy_px, c.cy_px, 0.0, 0.0, 1.0);
  return K;
}

cv::Mat DistortionRow(const std::array<double, 5>& d) {
  return (cv::Mat_<double>(1, 5) << d[0], d[1], d[2], d[3], d[4]);
}

void WriteCameraKeys(cv::FileStorage& fs, const PinholeCamera& c) {
  fs << "image_width" << c.width_px << "image_height" << c.height_px;
  fs << "camera_matrix" << CameraMatrix(c);
  fs << "distortion_coefficients" << DistortionRow(c.distortion);
}

}  // namespace

Status WriteCameraYaml(const std::filesystem::path& path, const PinholeCamera& camera) {
  return WriteYamlAtomically(path, [&](cv::FileStorage& fs) { WriteCameraKeys(fs, camera); });
}

Expected<PinholeCamera> ReadCameraYaml(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return MakeError(ErrorCode::kNotFound, "camera file " + path.string() + " does not exist");
  try {
    cv::FileStorage fs(path.string(), cv::FileStorage::READ);
    if (!fs.isOpened()) return MakeError(ErrorCode::kIoError, "camera file " + path.string() + " cannot be parsed");
    cv::Mat K, D;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    if (K.rows != 3 || K.cols != 3) return MakeError(ErrorCode::kInvalidArgument, path.string() + ": camera_matrix missing or not 3x3");
    if (D.total() != 5) return MakeError(ErrorCode::kInvalidArgument, path.string() + ": distortion_coefficients missing or not 5 values");
    PinholeCamera c;
    c.fx_px = K.at<double>(0, 0);
    c.skew_px = K.at<double>(0, 1);
    c.cx_px = K.at<double>(0, 2);
    c.fy_px = K.at<double>(1, 1);
    c.cy_px = K.at<double>(1, 2);
    for (int i = 0; i < 5; ++i) c.distortion[static_cast<size_t>(i)] = D.at<double>(i);
    c.width_px = static_cast<int>(fs["image_width"]);
    c.height_px = static_cast<int>(fs["image_height"]);
    if (c.width_px <= 0 || c.height_px <= 0) return MakeError(ErrorCode::kInvalidArgument, path.string() + ": image_width/image_height missing");
    return c;
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kIoError, "camera file " + path.string() + ": " + e.what());
  }
}

Expected<CameraToolReport> RunCameraCalibration(const CameraToolOptions& options) {
  CameraToolReport report;
  std::vector<BoardView> views;
  cv::Size size;
  std::string first_name;
  const auto board_pts = BoardCorners(options.board);
  CornerOptions co;
  co.detector = options.detector;
  co.cols = options.board.cols;
  co.rows = options.board.rows;
  size_t num_images = 0;
  auto process = [&](const std::string& name, const cv::Mat& img) -> Status {
    ++num_images;
    if (size.area() == 0) {
      size = img.size();
      first_name = name;
    } else if (img.size() != size) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "image " + name + " is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + " but " +
                           first_name + " is " + std::to_string(size.width) + "x" + std::to_string(size.height));
    }
    HPT_ASSIGN_OR_RETURN(auto found, FindChessboard(img, co));
    if (!found) {
      report.skipped.push_back(name);
      return Ok();
    }
    BoardView v;
    v.board_points = board_pts;
    v.image_points = std::move(found->corners);
    views.push_back(std::move(v));
    report.used.push_back(name);
    report.used_detectors.push_back(found->detector);
    return Ok();
  };
  if (!options.recording.empty()) {
    RecordingInputOptions ri = options.recording_input;
    ri.robot_topic.clear();  // images only
    HPT_TRY(ForEachRecordedImage(options.recording, ri, [&](const RecordedImage& r) { return process(r.name, r.image); }));
  } else {
    HPT_ASSIGN_OR_RETURN(const auto files, ListImages(options.images_dir));
    for (const auto& f : files) {
      HPT_ASSIGN_OR_RETURN(const cv::Mat img, ReadGreyImage(f));
      HPT_TRY(process(f.filename().string(), img));
    }
  }
  if (static_cast<int>(views.size()) < options.min_views) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "camera calibration: board found in " + std::to_string(views.size()) + " of " +
                         std::to_string(num_images) + " images (" + std::to_string(report.skipped.size()) +
                         " skipped), at least " + std::to_string(options.min_views) + " needed");
  }
  HPT_ASSIGN_OR_RETURN(report.result, CalibrateZhang(views, size.width, size.height, options.zhang));
  const ZhangResult& r = report.result;

  std::vector<Eigen::Vector2d> all_res;
  for (const auto& v : r.residuals_px) all_res.insert(all_res.end(), v.begin(), v.end());
  // Views whose noise scale is implausible against the rest (FlagNoisyViews), with their sigma.
  std::vector<std::string> noisy_names;
  std::string noisy_line;
  {
    std::vector<double> sorted = r.view_sigma_px;
    std::sort(sorted.begin(), sorted.end());
    const double median_px = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
    for (size_t v = 0; v < r.noisy_view.size(); ++v) {
      if (!r.noisy_view[v]) continue;
      noisy_names.push_back(report.used[v]);
      char item[256];
      std::snprintf(item, sizeof(item), "%s%s (sigma %.3f px)", noisy_line.empty() ? "" : ", ", report.used[v].c_str(),
                    r.view_sigma_px[v]);
      noisy_line += item;
    }
    if (!noisy_line.empty()) {
      char head[128];
      std::snprintf(head, sizeof(head), "  %d noisy view(s) %s, median view sigma %.3f px: ", r.num_noisy_views,
                    r.num_excluded_views > 0 ? "excluded" : "flagged, kept", median_px);
      noisy_line = head + noisy_line + "\n";
    }
  }
  if (!options.out_plot.empty()) {
    const cv::Mat plot = Concatenate({PlotScatter(all_res, 3.0 * r.sigma_px, "reprojection residuals (px), circle 3 sigma"),
                                      PlotBars(r.view_rms_px, "per-view RMS", "px")});
    HPT_TRY(WritePngAtomically(options.out_plot, plot));
  }
  HPT_TRY(WriteYamlAtomically(options.out_yaml, [&](cv::FileStorage& fs) {
    WriteCameraKeys(fs, r.camera);
    fs << "intrinsics_std" << std::vector<double>(r.intrinsics_std.begin(), r.intrinsics_std.end());
    fs << "distortion_std" << std::vector<double>(r.distortion_std.begin(), r.distortion_std.end());
    fs << "rms_px" << r.rms_px << "sigma_px" << r.sigma_px;
    fs << "num_views" << static_cast<int>(views.size());
    fs << "view_names" << report.used;
    fs << "view_rms_px" << r.view_rms_px;
    fs << "views_skipped" << report.skipped;
    fs << "view_sigma_px" << r.view_sigma_px;
    fs << "noisy_views" << noisy_names;
    fs << "num_noisy_views" << r.num_noisy_views << "num_excluded_views" << r.num_excluded_views;
    fs << "num_outliers" << r.num_outliers << "num_residuals" << r.num_residuals << "num_parameters" << r.num_parameters;
    fs << "solver_summary" << r.solver_summary;
    fs << "detector" << CornerDetectorName(options.detector);
    std::vector<std::string> view_detectors;
    for (const CornerDetector d : report.used_detectors) view_detectors.emplace_back(CornerDetectorName(d));
    fs << "view_detectors" << view_detectors;
    fs << "board_cols" << options.board.cols << "board_rows" << options.board.rows << "square_mm" << options.board.square_mm;
  }));

  char buf[2048];
  std::snprintf(buf, sizeof(buf),
                "camera calibration (%s detector): %zu views used, %zu skipped, image %dx%d\n%s"
                "  fx %.3f +- %.3f  fy %.3f +- %.3f px\n"
                "  cx %.3f +- %.3f  cy %.3f +- %.3f px\n"
                "  k1 %.5f +- %.5f  k2 %.5f +- %.5f  p1 %.6f  p2 %.6f  k3 %.5f\n"
                "  RMS %.4f px, sigma %.4f px, %d outliers flagged, M %d, P %d\n"
                "%s"
                "  %s\n  wrote %s%s%s\n",
                CornerDetectorName(options.detector), views.size(), report.skipped.size(), size.width, size.height,
                DetectorLine(options, report).c_str(),
                r.camera.fx_px, r.intrinsics_std[0], r.camera.fy_px, r.intrinsics_std[1], r.camera.cx_px,
                r.intrinsics_std[2], r.camera.cy_px, r.intrinsics_std[3], r.camera.distortion[0], r.distortion_std[0],
                r.camera.distortion[1], r.distortion_std[1], r.camera.distortion[2], r.camera.distortion[3],
                r.camera.distortion[4], r.rms_px, r.sigma_px, r.num_outliers, r.num_residuals, r.num_parameters,
                noisy_line.c_str(), r.solver_summary.c_str(), options.out_yaml.string().c_str(), options.out_plot.empty() ? "" : ", ",
                options.out_plot.string().c_str());
  report.text = buf;
  return report;
}

Expected<int> SynthesizeCameraDataset(const std::filesystem::path& dir, const PinholeCamera& camera,
                                      const ChessboardSpec& board, int num_views, std::uint64_t seed,
                                      const RenderOptions& render, bool fill_image) {
  RandomViewOptions vo;
  vo.min_distance_mm = 300.0;
  vo.max_distance_mm = 420.0;
  vo.max_tilt_deg = 35.0;
  if (fill_image) {
    // Distances at which the squares' region covers the image (upper bound, 5 % slack) and the
    // inner corners stay 15 px inside it (lower bound), for a board facing the camera squarely.
    const double sq = board.square_mm, margin_px = 15.0;
    const double far_mm = 0.95 * std::min((board.cols + 1) * sq * camera.fx_px / camera.width_px,
                                          (board.rows + 1) * sq * camera.fy_px / camera.height_px);
    const double near_mm = 1.05 * std::max((board.cols - 1) * sq * camera.fx_px / (camera.width_px - 2 * margin_px),
                                           (board.rows - 1) * sq * camera.fy_px / (camera.height_px - 2 * margin_px));
    if (near_mm >= far_mm) {
      return MakeError(ErrorCode::kInvalidArgument,
                       "a " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
                           " board cannot fill a " + std::to_string(camera.width_px) + "x" +
                           std::to_string(camera.height_px) +
                           " image with its inner corners inside it (its aspect differs too much from "
                           "the image's; e.g. 7x5 fills 640x480)");
    }
    vo.min_distance_mm = near_mm;
    vo.max_distance_mm = far_mm;
    vo.max_tilt_deg = 10.0;
    vo.max_spin_deg = 3.0;
    vo.centre_spread = 0.03;
    vo.margin_px = margin_px;
    vo.fill_image = true;
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return MakeError(ErrorCode::kIoError, "cannot create folder " + dir.string() + ": " + ec.message());
  std::mt19937_64 rng(seed);
  const auto poses = RandomBoardPoses(camera, board, num_views, vo, &rng);
  for (int i = 0; i < num_views; ++i) {
    RenderOptions ro = render;
    ro.seed = seed * 1000 + static_cast<std::uint64_t>(i);
    char name[32];
    std::snprintf(name, sizeof(name), "view_%02d.png", i);
    HPT_TRY(WritePngAtomically(dir / name, RenderBoard(camera, board, poses[static_cast<size_t>(i)], ro)));
  }
  HPT_TRY(WriteCameraYaml(dir / "truth.yaml", camera));
  return num_views;
}

}  // namespace hpt::calib
