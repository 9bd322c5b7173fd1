// Writes a taught path for the weld job checks: the twin's operator traces the paper's trapezium
// (segment 0), the TOB is lost for a while (a tob_lost break), then the operator traces the arc
// (segment 1); every 10 cycles of 28 ms a vector of the tip P, with the live demo's hand jitter
// (0.05 mm up to 4.5 Hz) and the taught tip's noise (0.03 mm per axis), seeded.
//   hpt_weld_job_write_taught_path <out.csv>
#include <cstdio>
#include <random>

#include "hpt/core/state_vector.h"
#include "hpt/path_store/path.h"
#include "hpt/sim_world/sim_world.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: hpt_weld_job_write_taught_path <out.csv>\n");
    return 2;
  }
  namespace sw = hpt::sim_world;
  hpt::path_store::Path path;
  path.of = hpt::path_store::PathOf::kP;
  std::mt19937 rng(2005);
  std::normal_distribution<double> noise(0.0, 0.03);
  double t_offset = 0.0;
  int segment = 0;
  for (sw::Script script : {sw::Script::kTrapezium, sw::Script::kArc}) {
    sw::SimWorldConfig c;
    c.script = script;
    c.start_dwell_s = 0.5;
    c.end_dwell_s = 0.0;
    c.speed.speed_mm_s = 25.0;
    c.speed.accel_mm_s2 = 60.0;
    c.speed.vertex_dwell_s = 0.4;
    c.jitter.position_sigma_mm = 0.05;
    c.jitter.angle_sigma_deg = 0.02;
    c.jitter.band_hz = 4.5;
    c.jitter.seed = static_cast<std::uint64_t>(7 + segment);
    auto world = sw::SimWorld::Create(c);
    if (!world) {
      std::fprintf(stderr, "write_taught_path: %s\n", world.error().ToString().c_str());
      return 1;
    }
    if (segment > 0) {
      hpt::path_store::PathBreak b;
      b.before_index = static_cast<int>(path.points.size());
      b.reason = hpt::path_store::BreakReason::kTobLost;
      b.start_time_s = path.points.back().time_s;
      b.end_time_s = b.start_time_s + 2.0;
      path.breaks.push_back(b);
      t_offset = b.end_time_s;
    }
    for (double t = world->motion_start_s(); t <= world->motion_end_s() + 1e-9; t += 0.28) {
      const auto truth = world->At(hpt::SecondsToNs(t));
      hpt::path_store::PathPoint q;
      q.index = static_cast<int>(path.points.size());
      q.time_s = t_offset + t - world->motion_start_s();
      q.w = hpt::ToStateVector(truth.X_W_P);
      q.w.x_mm += noise(rng), q.w.y_mm += noise(rng), q.w.z_mm += noise(rng);
      q.sources_seen = 3;
      q.frames_used = 10;
      q.segment = segment;
      path.points.push_back(q);
    }
    ++segment;
  }
  hpt::path_store::PathBreak end;
  end.before_index = static_cast<int>(path.points.size());
  end.reason = hpt::path_store::BreakReason::kEnd;
  end.start_time_s = end.end_time_s = path.points.back().time_s;
  path.breaks.push_back(end);
  if (auto s = hpt::path_store::WritePathCsv(argv[1], path); !s) {
    std::fprintf(stderr, "write_taught_path: %s\n", s.error().ToString().c_str());
    return 1;
  }
  std::printf("write_taught_path: %zu points in 2 segments written to %s\n", path.points.size(), argv[1]);
  return 0;
}
