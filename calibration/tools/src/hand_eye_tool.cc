#include "hpt/calib/hand_eye_tool.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include <Eigen/Geometry>

#include <opencv2/calib3d.hpp>

#include "hpt/calib/camera_tool.h"
#include "hpt/calib/chessboard_corners.h"
#include "hpt/calib/tool_io.h"
#include "hpt/core/config.h"

namespace hpt::calib {
namespace {

PinholeCamera SyntheticCamera() {
  PinholeCamera c;
  c.fx_px = 812.0;
  c.fy_px = 798.0;
  c.cx_px = 324.5;
  c.cy_px = 236.0;
  c.distortion = {-0.21, 0.09, 0.0012, -0.0007, 0.0};
  return c;
}

Expected<Pose> SolveBoardPose(const PinholeCamera& cam, const BoardView& v) {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (size_t i = 0; i < v.board_points.size(); ++i) {
    obj.emplace_back(v.board_points[i].x(), v.board_points[i].y(), v.board_points[i].z());
    img.emplace_back(v.image_points[i].x(), v.image_points[i].y());
  }
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx_px, cam.skew_px, cam.cx_px, 0, cam.fy_px, cam.cy_px, 0, 0, 1);
  cv::Mat D = (cv::Mat_<double>(1, 5) << cam.distortion[0], cam.distortion[1], cam.distortion[2], cam.distortion[3],
               cam.distortion[4]);
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(obj, img, K, D, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
      return MakeError(ErrorCode::kNotConverged, "solvePnP failed");
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kInternal, std::string("solvePnP: ") + e.what());
  }
  return MakePose(RotationExp(Eigen::Vector3d(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2))),
                  Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
}

}  // namespace

Expected<HandEyeToolReport> RunHandEyeCalibration(const HandEyeToolOptions& options) {
  const bool from_recording = !options.recording.empty();
  std::vector<CsvRow> rows;
  if (!from_recording) {
    HPT_ASSIGN_OR_RETURN(rows, ReadCsv(options.poses_csv));
  }
  const std::string file = options.poses_csv.string();
  HandEyeToolReport report;
  std::vector<Pose> X_W_F, X_C_B;
  CornerObservations corners;
  bool image_mode = from_recording;
  if (!rows.empty()) image_mode = rows[0].fields.size() == 7;
  if (image_mode) {
    HPT_ASSIGN_OR_RETURN(corners.camera, ReadCameraYaml(options.camera_yaml));
  }
  CornerOptions co;
  co.cols = options.board.cols;
  co.rows = options.board.rows;
  // One image station: the board's corners and PnP pose, or skipped (counted) without a board.
  auto add_image_station = [&](const std::string& name, const cv::Mat& img, const Pose& robot) -> Status {
    if (img.cols != corners.camera.width_px || img.rows != corners.camera.height_px) {
      return MakeError(ErrorCode::kInvalidArgument, "image " + name + " is " + std::to_string(img.cols) + "x" +
                                                        std::to_string(img.rows) + " but the camera file says " +
                                                        std::to_string(corners.camera.width_px) + "x" +
                                                        std::to_string(corners.camera.height_px));
    }
    HPT_ASSIGN_OR_RETURN(const auto found, DetectChessboard(img, co));
    if (!found) {
      report.skipped.push_back(name);
      return Ok();
    }
    BoardView v;
    v.board_points = BoardCorners(options.board);
    v.image_points = *found;
    HPT_ASSIGN_OR_RETURN(const Pose board, SolveBoardPose(corners.camera, v));
    corners.views.push_back(std::move(v));
    X_W_F.push_back(robot);
    X_C_B.push_back(board);
    report.used.push_back(name);
    return Ok();
  };
  if (from_recording) {
    HPT_TRY(ForEachRecordedImage(options.recording, options.recording_input, [&](const RecordedImage& r) -> Status {
      if (!r.X_W_F) {
        report.without_pose.push_back(r.name);
        return Ok();
      }
      return add_image_station(r.name, r.image, *r.X_W_F);
    }));
  }
  for (const auto& row : rows) {
    if (image_mode) {
      if (row.fields.size() != 7) {
        return MakeError(ErrorCode::kInvalidArgument, file + ":" + std::to_string(row.line) + ": " +
                                                          std::to_string(row.fields.size()) +
                                                          " fields, need 7 (image,x,y,z,rx,ry,rz)");
      }
      HPT_ASSIGN_OR_RETURN(const Pose robot, ParsePose(row, 1, file));
      HPT_ASSIGN_OR_RETURN(const cv::Mat img, ReadGreyImage(options.images_dir / row.fields[0]));
      HPT_TRY(add_image_station(row.fields[0], img, robot));
    } else {
      if (row.fields.size() != 12) {
        return MakeError(ErrorCode::kInvalidArgument, file + ":" + std::to_string(row.line) + ": " +
                                                          std::to_string(row.fields.size()) +
                                                          " fields, need 12 (robot x..rz, board x..rz)");
      }
      HPT_ASSIGN_OR_RETURN(const Pose robot, ParsePose(row, 0, file));
      HPT_ASSIGN_OR_RETURN(const Pose board, ParsePose(row, 6, file));
      X_W_F.push_back(robot);
      X_C_B.push_back(board);
      report.used.push_back("line " + std::to_string(row.line));
    }
  }
  if (X_W_F.size() < 3) {
    return MakeError(ErrorCode::kInvalidArgument, "hand-eye: " + std::to_string(X_W_F.size()) + " usable stations (" +
                                                      std::to_string(report.skipped.size()) + " skipped without a board, " +
                                                      std::to_string(report.without_pose.size()) +
                                                      " without a robot state), at least 3 needed");
  }
  HPT_ASSIGN_OR_RETURN(report.result, CalibrateRobotWorldHandEye(X_W_F, X_C_B, options.solver,
                                                                 image_mode ? &corners : nullptr));
  HPT_ASSIGN_OR_RETURN(const HandEyeResult axxb, CalibrateHandEye(X_W_F, X_C_B, options.solver));
  report.X_F_C_axxb = axxb.X_F_C;
  const HandEyeResult& r = report.result;
  std::vector<double> rot_deg, trans;
  for (size_t i = 0; i < r.rotation_residual_rad.size(); ++i) {
    rot_deg.push_back(RadToDeg(r.rotation_residual_rad[i]));
    trans.push_back(r.translation_residual[i]);
  }
  if (!options.out_plot.empty()) {
    std::vector<cv::Mat> plots = {PlotBars(trans, "per-station board translation residual", "mm")};
    if (!r.reprojection_rms_px.empty()) plots.push_back(PlotBars(r.reprojection_rms_px, "per-station reprojection RMS", "px"));
    HPT_TRY(WritePngAtomically(options.out_plot, Concatenate(plots)));
  }
  HPT_TRY(WriteYamlAtomically(options.out_yaml, [&](cv::FileStorage& fs) {
    fs << "X_F_C" << ToCvMatrix(r.X_F_C) << "X_W_B" << ToCvMatrix(r.X_W_B);
    fs << "X_F_C_std" << std::vector<double>(r.X_F_C_std.begin(), r.X_F_C_std.end());
    fs << "X_F_C_axxb" << ToCvMatrix(report.X_F_C_axxb);
    fs << "reduced_chi2" << r.reduced_chi2;
    fs << "station_names" << report.used;
    fs << "station_rotation_residual_deg" << rot_deg << "station_translation_residual_mm" << trans;
    fs << "station_reprojection_rms_px" << r.reprojection_rms_px;
    fs << "stations_skipped" << report.skipped;
    fs << "stations_without_robot_state" << report.without_pose;
    if (from_recording) fs << "recording" << options.recording.string();
    fs << "refined_on" << (image_mode ? "reprojection" : "poses");
    fs << "solver_summary" << r.solver_summary;
  }));
  const Eigen::Vector3d t = r.X_F_C.translation(), w = RotationLog(r.X_F_C.linear());
  const double d_axxb_deg = RadToDeg(RotationAngleBetween(r.X_F_C.linear(), report.X_F_C_axxb.linear()));
  const double d_axxb_mm = (r.X_F_C.translation() - report.X_F_C_axxb.translation()).norm();
  char buf[2048];
  std::snprintf(buf, sizeof(buf),
                "hand-eye (AX = YB, refined on %s): %zu stations used, %zu skipped, %zu without robot state\n"
                "  X_F_C t = (%.3f, %.3f, %.3f) mm +- (%.3f, %.3f, %.3f)\n"
                "        r = (%.5f, %.5f, %.5f) rad +- (%.5f, %.5f, %.5f)\n"
                "  AX = XB estimate differs by %.4f deg, %.3f mm; reduced chi2 %.3f\n"
                "  %s\n  wrote %s%s%s\n",
                image_mode ? "reprojection" : "pose residuals", X_W_F.size(), report.skipped.size(),
                report.without_pose.size(), t.x(), t.y(), t.z(),
                r.X_F_C_std[3], r.X_F_C_std[4], r.X_F_C_std[5], w.x(), w.y(), w.z(), r.X_F_C_std[0], r.X_F_C_std[1],
                r.X_F_C_std[2], d_axxb_deg, d_axxb_mm, r.reduced_chi2, r.solver_summary.c_str(),
                options.out_yaml.string().c_str(), options.out_plot.empty() ? "" : ", ", options.out_plot.string().c_str());
  report.text = buf;
  return report;
}

namespace {

// The synthetic hand-eye scene: the camera 80 mm off the flange, the board 0.9 m away in W, board
// views 300-420 mm from the camera, robot poses with 0.1 mm / 0.0005 rad noise.
struct HandEyeScene {
  PinholeCamera cam = SyntheticCamera();
  ChessboardSpec board{9, 6, 25.0};
  Pose X_F_C = MakePose(RotationExp(Eigen::Vector3d(0.1, -0.2, 0.3)), Eigen::Vector3d(80, -20, 40));
  Pose X_W_B = MakePose(RotationExp(Eigen::Vector3d(3.0, 0.1, 0.0)), Eigen::Vector3d(900, 100, -50));
  std::vector<Pose> X_C_B, X_W_F;  // true board views, measured (noisy) robot poses
  std::vector<cv::Mat> images;
};

HandEyeScene MakeHandEyeScene(int num_stations, std::uint64_t seed) {
  HandEyeScene s;
  std::mt19937_64 rng(seed);
  RandomViewOptions vo;
  vo.min_distance_mm = 300.0;
  vo.max_distance_mm = 420.0;
  vo.max_tilt_deg = 35.0;
  s.X_C_B = RandomBoardPoses(s.cam, s.board, num_stations, vo, &rng);
  std::normal_distribution<double> nr(0.0, 0.0005), nt(0.0, 0.1);
  for (int i = 0; i < num_stations; ++i) {
    RenderOptions ro;
    ro.seed = seed * 1000 + static_cast<std::uint64_t>(i);
    s.images.push_back(RenderBoard(s.cam, s.board, s.X_C_B[static_cast<size_t>(i)], ro));
    const Pose X = s.X_W_B * s.X_C_B[static_cast<size_t>(i)].inverse() * s.X_F_C.inverse();
    s.X_W_F.push_back(MakePose(RotationExp(RotationLog(X.linear()) + Eigen::Vector3d(nr(rng), nr(rng), nr(rng))),
                               X.translation() + Eigen::Vector3d(nt(rng), nt(rng), nt(rng))));
  }
  return s;
}

Status WriteTruth(const std::filesystem::path& dir, const HandEyeScene& s) {
  HPT_TRY(WriteCameraYaml(dir / "camera.yaml", s.cam));
  return WriteYamlAtomically(dir / "truth.yaml", [&](cv::FileStorage& fs) {
    fs << "X_F_C" << ToCvMatrix(s.X_F_C) << "X_W_B" << ToCvMatrix(s.X_W_B);
  });
}

}  // namespace

Expected<int> SynthesizeHandEyeDataset(const std::filesystem::path& dir, int num_stations, std::uint64_t seed) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return MakeError(ErrorCode::kIoError, "cannot create folder " + dir.string() + ": " + ec.message());
  const HandEyeScene s = MakeHandEyeScene(num_stations, seed);
  std::string csv = "image,x_mm,y_mm,z_mm,rx_rad,ry_rad,rz_rad\n";
  for (int i = 0; i < num_stations; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "view_%02d.png", i);
    HPT_TRY(WritePngAtomically(dir / name, s.images[static_cast<size_t>(i)]));
    csv += std::string(name) + "," + FormatPose(s.X_W_F[static_cast<size_t>(i)]) + "\n";
  }
  HPT_TRY(WriteFileAtomically(dir / "poses.csv", csv));
  HPT_TRY(WriteTruth(dir, s));
  return num_stations;
}

Expected<SyntheticRecordingInfo> SynthesizeHandEyeRecording(const std::filesystem::path& mcap, int num_stations,
                                                            std::uint64_t seed) {
  const std::filesystem::path dir = mcap.parent_path().empty() ? std::filesystem::path(".") : mcap.parent_path();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return MakeError(ErrorCode::kIoError, "cannot create folder " + dir.string() + ": " + ec.message());
  const HandEyeScene s = MakeHandEyeScene(num_stations, seed);
  HPT_ASSIGN_OR_RETURN(auto writer, RecordingWriter::Create(mcap, RecordingInputOptions{}));
  SyntheticRecordingInfo info;
  constexpr int64_t kT0 = 1'000'000'000, kCycle = 4'000'000, kHold = 200'000'000, kMove = 200'000'000;
  constexpr int64_t kLogLatency = 150'000;  // reception 0.15 ms after the stamp
  uint32_t cycle = 0;
  uint64_t image_seq = 0;
  auto log = [](int64_t t) { return static_cast<uint64_t>(t + kLogLatency); };
  // An image before the first robot state: delivered without a pose (counted, not used).
  HPT_TRY(writer->AddImage(kT0 - 50'000'000, image_seq++, s.images[0], log(kT0 - 50'000'000)));
  ++info.images_without_robot_state;
  const int64_t segment = kHold + kMove;
  const int64_t t_end = kT0 + static_cast<int64_t>(num_stations) * segment - kMove;
  for (int64_t t = kT0; t <= t_end; t += kCycle) {
    // Hold at station k for kHold, then move to k + 1 over kMove (linear, slerp).
    const int64_t k = (t - kT0) / segment, in = (t - kT0) % segment;
    Pose X = s.X_W_F[static_cast<size_t>(k)];
    if (in > kHold && k + 1 < num_stations) {
      const double a = static_cast<double>(in - kHold) / static_cast<double>(kMove);
      const Pose& Y = s.X_W_F[static_cast<size_t>(k + 1)];
      const Eigen::Quaterniond q0(X.linear()), q1(Y.linear());
      X = MakePose(q0.slerp(a, q1).toRotationMatrix(), (1.0 - a) * X.translation() + a * Y.translation());
    }
    HPT_TRY(writer->AddRobotState(t, cycle++, X, log(t)));
    // One image per hold, 1.3 ms off the robot cycle, exposure mid-point 100 ms into the hold.
    if (in == 100'000'000) {
      const int64_t ts = t + 1'300'000;
      HPT_TRY(writer->AddImage(ts, image_seq++, s.images[static_cast<size_t>(k)], log(ts)));
      ++info.stations;
      // A frame without the board (the operator's hand in front of it) 40 ms later.
      if (k == 1) {
        HPT_TRY(writer->AddImage(ts + 40'000'000, image_seq++, cv::Mat(480, 640, CV_8UC1, cv::Scalar(90)), log(ts + 40'000'000)));
        ++info.images_without_board;
      }
    }
  }
  HPT_TRY(writer->Close());
  info.robot_states = static_cast<int>(cycle);
  info.images = static_cast<int>(image_seq);
  HPT_TRY(WriteTruth(dir, s));
  return info;
}

}  // namespace hpt::calib
