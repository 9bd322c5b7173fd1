// The intruder of two_pc_security_test (and, with the client's identity, its control): a
// participant built from a ParticipantConfig file that publishes flange screws (world frame,
// unstamped, so that no stamp check refuses them) and optionally path set points on the real
// topics hpt/robot/screw and hpt/robot/set_point, at the adapter of the server PC.
//
//   intruder PARTICIPANT_FILE WAIT_S BURST_S V_MM_S [--set-points] [--until-matched]
//
// It waits up to WAIT_S s for a remote participant (discovery announcements are in clear, so
// even a refused participant sees the secured ones), then publishes for BURST_S s at 100 Hz a
// screw of V_MM_S mm/s along x (and with --set-points a set point 50 mm along x from the origin
// pose of W). With --until-matched (the control, whose writer is to match) the burst starts once
// a reader of the screws has matched, within WAIT_S s more: a secured match on a loaded machine
// can take longer than the burst. Prints "intruder: published N screws and M set points, K matched readers of the
// screws". Exit codes: 0 published, 1 no remote participant within WAIT_S, 2 bad command line
// or participant file, 3 its own permissions refuse a writer (printed), 4 DDS set-up failed.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "hpt/framework/participant.h"
#include "hpt/msg/robot.h"

namespace {

namespace fw = hpt::framework;

// A positive number from argv, or -1.
double Number(const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  return end != text && *end == '\0' && v >= 0 ? v : -1;
}

}  // namespace

int main(int argc, char** argv) {
  bool set_points = false, until_matched = false, bad = argc < 5;
  for (int i = 5; i < argc; ++i) {
    if (std::strcmp(argv[i], "--set-points") == 0) {
      set_points = true;
    } else if (std::strcmp(argv[i], "--until-matched") == 0) {
      until_matched = true;
    } else {
      bad = true;
    }
  }
  if (bad) {
    std::fprintf(stderr, "usage: intruder PARTICIPANT_FILE WAIT_S BURST_S V_MM_S [--set-points] [--until-matched]\n");
    return 2;
  }
  const double wait_s = Number(argv[2]), burst_s = Number(argv[3]), v_mm_s = Number(argv[4]);
  if (wait_s < 0 || burst_s < 0 || v_mm_s < 0) {
    std::fprintf(stderr, "intruder: WAIT_S '%s', BURST_S '%s' and V_MM_S '%s' must be numbers >= 0\n", argv[2], argv[3],
                 argv[4]);
    return 2;
  }
  auto config = fw::LoadParticipantConfig(argv[1]);
  if (!config) {
    std::fprintf(stderr, "intruder: %s\n", config.error().ToString().c_str());
    return 2;
  }
  auto participant = fw::Participant::Create(*config);
  if (!participant) {
    std::fprintf(stderr, "intruder: %s\n", participant.error().ToString().c_str());
    return 4;
  }
  auto screws = (*participant)->CreatePublisher<hpt::msg::FlangeScrew>(fw::topics::kFlangeScrew);
  if (!screws) {
    std::printf("intruder: its own permissions refuse a writer on %s: %s\n", fw::topics::kFlangeScrew.name.c_str(),
                screws.error().ToString().c_str());
    return 3;
  }
  std::unique_ptr<fw::Publisher<hpt::msg::PathSetPoint>> targets;
  if (set_points) {
    auto t = (*participant)->CreatePublisher<hpt::msg::PathSetPoint>(fw::topics::kPathSetPoint);
    if (!t) {
      std::printf("intruder: its own permissions refuse a writer on %s: %s\n", fw::topics::kPathSetPoint.name.c_str(),
                  t.error().ToString().c_str());
      return 3;
    }
    targets = std::move(*t);
  }
  if (!(*participant)->WaitForParticipants(1, static_cast<hpt::TimeNs>(wait_s * 1e9))) {
    std::printf("intruder: no remote participant within %.1f s\n", wait_s);
    return 1;
  }
  // A writer that can match does so within a second or two of discovery on a quiet machine; the
  // burst is long enough for the adapter to take it (or refuse it) whatever the matching time.
  if (until_matched) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
    while ((*screws)->matched() == 0 && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  long screws_sent = 0, set_points_sent = 0;
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  while (std::chrono::steady_clock::now() - start < std::chrono::duration<double>(burst_s)) {
    hpt::msg::FlangeScrew s;
    s.frame(hpt::msg::kScrewWorld);
    s.v_mm_s({v_mm_s, 0.0, 0.0});
    s.w_deg_s({0.0, 0.0, 0.0});
    if ((*screws)->Publish(s)) ++screws_sent;
    if (targets) {
      hpt::msg::PathSetPoint p;
      p.index(1);
      p.w_t().x_mm(50.0);
      if (targets->Publish(p)) ++set_points_sent;
    }
    next += std::chrono::milliseconds(10);
    std::this_thread::sleep_until(next);
  }
  std::printf("intruder: published %ld screws and %ld set points, %d matched readers of the screws\n", screws_sent,
              set_points_sent, (*screws)->matched());
  return 0;
}
