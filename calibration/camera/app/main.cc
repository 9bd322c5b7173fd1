// hpt_calibrate_camera: Zhang calibration from a folder of board images or a recorded session
// (see camera_tool.h).
#include <cstdio>
#include <string>

#include "hpt/calib/camera_tool.h"
#include "hpt/cli/command_line.h"

int main(int argc, char** argv) {
  hpt::cli::App app{"Zhang camera calibration from chessboard images"};
  std::string images, recording, image_topic = "hpt/vision/complex_image_vga", out = "camera.yaml", plot = "camera_residuals.png", detector = "auto", synth;
  int cols = 9, rows = 6, views = 15, stride = 1;
  double square_mm = 25.0;
  bool robust = false, no_margin = false, keep_noisy_views = false;
  app.add_option("--images", images, "folder of board images");
  app.add_option("--recording", recording, "recorded session (MCAP) to read the board images from");
  app.add_option("--image-topic", image_topic, "image topic in the recording (ComplexImageVga/Sxga)");
  app.add_option("--stride", stride, "use every n-th recorded image")->check(hpt::cli::PositiveNumber());
  app.add_option("--out", out, "calibration YAML to write");
  app.add_option("--plot", plot, "residual plot PNG to write");
  app.add_option("--detector", detector,
                 "auto | template | opencv | opencv_sb; auto (default): the paper's template detector, and on an "
                 "image where it finds no board (e.g. a board without a light margin) OpenCV's "
                 "findChessboardCorners, then findChessboardCornersSB; the report counts the boards each found")
      ->check(hpt::cli::IsMember({"auto", "template", "opencv", "opencv_sb"}));
  app.add_option("--cols", cols, "inner corners per row");
  app.add_option("--rows", rows, "inner corners per column");
  app.add_option("--square-mm", square_mm, "square size, mm");
  app.add_flag("--robust", robust, "Cauchy loss, then reject flagged outliers and re-solve");
  app.add_flag("--keep-noisy-views", keep_noisy_views,
               "only flag, do not exclude, views whose noise is implausible against the rest (> 8x the median "
               "view sigma and a robust z-score of ln sigma > 3.5)");
  app.add_option("--synthesize", synth, "render a synthetic data set into this folder and exit");
  app.add_option("--views", views, "views to synthesize");
  app.add_flag("--no-margin", no_margin,
               "with --synthesize: boards printed without a light margin that fill the image (e.g. --cols 7 --rows 5)");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  hpt::calib::ChessboardSpec board{cols, rows, square_mm};
  if (!synth.empty()) {
    hpt::calib::PinholeCamera cam;
    cam.fx_px = 812.0;
    cam.fy_px = 798.0;
    cam.cx_px = 324.5;
    cam.cy_px = 236.0;
    cam.distortion = {-0.21, 0.09, 0.0012, -0.0007, 0.0};
    hpt::calib::RenderOptions render;
    if (no_margin) render.margin_squares = 0.0;
    const auto n = hpt::calib::SynthesizeCameraDataset(synth, cam, board, views, 1, render, no_margin);
    if (!n) {
      std::fprintf(stderr, "error: %s\n", n.error().ToString().c_str());
      return 1;
    }
    std::printf("wrote %d board images and truth.yaml to %s\n", *n, synth.c_str());
    return 0;
  }
  if (images.empty() == recording.empty()) {
    std::fprintf(stderr, "error: give one of --images and --recording (or --synthesize)\n");
    return 2;
  }
  hpt::calib::CameraToolOptions opt;
  opt.images_dir = images;
  opt.recording = recording;
  opt.recording_input.image_topic = image_topic;
  opt.recording_input.stride = stride;
  opt.board = board;
  const auto parsed_detector = hpt::calib::ParseCornerDetector(detector);
  if (!parsed_detector) {
    std::fprintf(stderr, "error: --detector: %s\n", parsed_detector.error().ToString().c_str());
    return 2;
  }
  opt.detector = *parsed_detector;
  if (robust) {
    opt.zhang.loss = hpt::calib::RobustLoss::kCauchy;
    opt.zhang.reject_outliers = true;
  }
  opt.zhang.exclude_noisy_views = !keep_noisy_views;
  opt.out_yaml = out;
  opt.out_plot = plot;
  const auto r = hpt::calib::RunCameraCalibration(opt);
  if (!r) {
    std::fprintf(stderr, "error: %s\n", r.error().ToString().c_str());
    return 1;
  }
  std::fputs(r->text.c_str(), stdout);
  return 0;
}
