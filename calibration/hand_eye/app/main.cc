// hpt_calibrate_hand_eye: X_F_C and X_W_B from robot poses and board images, from a CSV file or
// a recorded session (see hand_eye_tool.h).
#include <cstdio>
#include <string>

#include "hpt/calib/hand_eye_tool.h"
#include "hpt/cli/command_line.h"

int main(int argc, char** argv) {
  hpt::cli::App app{"Hand-eye calibration (AX = YB refined on reprojection error, AX = XB for comparison)"};
  std::string poses, recording, synth_recording, images = ".", camera = "camera.yaml", out = "hand_eye.yaml", plot = "hand_eye_residuals.png", synth;
  int cols = 9, rows = 6, stations = 12;
  double square_mm = 25.0;
  hpt::calib::HandEyeToolOptions opt;
  app.add_option("--poses", poses, "station CSV (image,x,y,z,rx,ry,rz or 12 pose numbers)");
  app.add_option("--recording", recording, "recorded session (MCAP): board images and time-aligned robot states");
  app.add_option("--image-topic", opt.recording_input.image_topic, "image topic in the recording");
  app.add_option("--robot-topic", opt.recording_input.robot_topic, "RobotState topic in the recording");
  double max_gap_ms = 20.0;
  app.add_option("--max-robot-gap-ms", max_gap_ms, "largest distance of a bracketing robot state, ms")
      ->check(hpt::cli::PositiveNumber());
  app.add_option("--stride", opt.recording_input.stride, "use every n-th recorded image")->check(hpt::cli::PositiveNumber());
  app.add_option("--synthesize-recording", synth_recording,
                 "write a synthetic recorded session (MCAP, camera.yaml and truth.yaml beside it) and exit");
  app.add_option("--images", images, "folder of the images named in the CSV");
  app.add_option("--camera", camera, "camera calibration YAML (image mode)");
  app.add_option("--out", out, "hand-eye YAML to write");
  app.add_option("--plot", plot, "residual plot PNG to write");
  app.add_option("--cols", cols, "inner corners per row");
  app.add_option("--rows", rows, "inner corners per column");
  app.add_option("--square-mm", square_mm, "square size, mm");
  app.add_option("--robot-rot-sigma", opt.solver.noise.robot_rotation_rad, "robot rotation noise, rad");
  app.add_option("--robot-trans-sigma", opt.solver.noise.robot_translation, "robot translation noise, mm");
  app.add_option("--pixel-sigma", opt.solver.noise.pixel_px, "corner noise, px");
  app.add_option("--synthesize", synth, "render a synthetic data set into this folder and exit");
  app.add_option("--stations", stations, "stations to synthesize");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (!synth.empty()) {
    const auto n = hpt::calib::SynthesizeHandEyeDataset(synth, stations, 1);
    if (!n) {
      std::fprintf(stderr, "error: %s\n", n.error().ToString().c_str());
      return 1;
    }
    std::printf("wrote %d stations (images, poses.csv, camera.yaml, truth.yaml) to %s\n", *n, synth.c_str());
    return 0;
  }
  if (!synth_recording.empty()) {
    const auto n = hpt::calib::SynthesizeHandEyeRecording(synth_recording, stations, 1);
    if (!n) {
      std::fprintf(stderr, "error: %s\n", n.error().ToString().c_str());
      return 1;
    }
    std::printf("wrote %s: %d images (%d stations, %d without a board, %d before the robot states), %d robot states\n",
                synth_recording.c_str(), n->images, n->stations, n->images_without_board, n->images_without_robot_state,
                n->robot_states);
    return 0;
  }
  if (poses.empty() == recording.empty()) {
    std::fprintf(stderr, "error: give one of --poses and --recording (or --synthesize)\n");
    return 2;
  }
  opt.poses_csv = poses;
  opt.recording = recording;
  opt.recording_input.max_robot_gap_ns = static_cast<int64_t>(max_gap_ms * 1e6);
  opt.images_dir = images;
  opt.camera_yaml = camera;
  opt.board = {cols, rows, square_mm};
  opt.out_yaml = out;
  opt.out_plot = plot;
  const auto r = hpt::calib::RunHandEyeCalibration(opt);
  if (!r) {
    std::fprintf(stderr, "error: %s\n", r.error().ToString().c_str());
    return 1;
  }
  std::fputs(r->text.c_str(), stdout);
  return 0;
}
