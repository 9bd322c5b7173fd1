// hpt_calibrate_psvs: joint PSVS calibration from corners in both virtual views (psvs_tool.h).
#include <cstdio>
#include <string>

#include "hpt/calib/psvs_tool.h"
#include "hpt/cli/command_line.h"

int main(int argc, char** argv) {
  hpt::cli::App app{"PSVS joint calibration (both virtual views, shared real camera) and mirrors alignment check"};
  std::string corners, nominal, out = "psvs.yaml", plot = "psvs_residuals.png", synth;
  app.add_option("--corners", corners, "corner CSV (view,x_mm,y_mm,uR,vR,uL,vL)");
  app.add_option("--nominal", nominal, "nominal PSVS file (image size, mirror geometry)");
  app.add_option("--out", out, "PSVS calibration file to write");
  app.add_option("--plot", plot, "residual plot PNG to write");
  app.add_option("--synthesize", synth, "write a synthetic data set into this folder and exit");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (!synth.empty()) {
    const auto n = hpt::calib::SynthesizePsvsDataset(synth, 1);
    if (!n) {
      std::fprintf(stderr, "error: %s\n", n.error().ToString().c_str());
      return 1;
    }
    std::printf("wrote %d views (corners.csv, nominal.yaml, truth.yaml) to %s\n", *n, synth.c_str());
    return 0;
  }
  if (corners.empty()) {
    std::fprintf(stderr, "error: --corners (or --synthesize) is required\n");
    return 2;
  }
  const auto r = hpt::calib::RunPsvsCalibration({corners, nominal, out, plot});
  if (!r) {
    std::fprintf(stderr, "error: %s\n", r.error().ToString().c_str());
    return 1;
  }
  std::fputs(r->text.c_str(), stdout);
  return 0;
}
