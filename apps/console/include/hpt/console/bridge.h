#pragma once
/// @file
/// hpt_console's DDS side: one participant of its own, outside the real-time chain.
///
/// Inputs: every HumanPT topic a remote writer announces (discovery, as the recorder does: raw
/// readers with the writer's reliability and durability, framework/raw.h), each forwarded as a
/// Foxglove channel with encoding `cdr`, schemaEncoding `omgidl` and the IDL text the recorder
/// stores (recorder::IdlSchemaFor). Decoded for the derived channels (JSON, Foxglove's
/// well-known schemas): the complex image (foxglove.RawImage, mono8), the blobs
/// (foxglove.ImageAnnotations, see BlobAnnotations), the frames W->F, W->G, W->P, F->C (from a
/// full TOB state: X_W_F^-1 X_W_G X_C_G^-1) and C->G_in_C (foxglove.FrameTransforms, m and
/// quaternions), the taught path (foxglove.SceneUpdate in W,
/// m: TaughtPathScene, with the path's breaks from topics::kPathBreak), and `hpt_console/state`
/// (the console's own summary for its page, with the segments and breaks).
///
/// Outputs (only on request): msg::ExtractorSettings on topics::kExtractorSettings,
/// msg::ControllerSettings on topics::kControllerSettings (composed from what the PBVS and the
/// path store report, with the requested fields changed), msg::RecorderCommand on
/// topics::kRecorderCommand. Parameters are answered from the applied-settings topics
/// (kExtractorSettingsApplied, kControllerSettingsApplied): read back, never echoed.
///
/// Threads: raw readers' handlers run on Fast DDS listener threads; they decode, hand payloads
/// to ConsoleServer::Publish (which never blocks on a socket) and update the summary under one
/// mutex. Poll() (the app's loop, every 100 ms) subscribes to newly discovered topics and
/// publishes the summary and the path. SetParameters and CallService run on civetweb's threads
/// and wait (at most `set_timeout_s`) for the components' reports.

#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "hpt/console/server.h"
#include "hpt/core/expected.h"
#include "hpt/framework/participant.h"
#include "hpt/framework/raw.h"
#include "hpt/msg/robot.h"
#include "hpt/msg/settings.h"
#include "hpt/msg/teach.h"
#include "hpt/models/psvs_camera.h"
#include "hpt/models/tob_model.h"
#include "hpt/msg/vision.h"
#include "hpt/recorder/topic_filter.h"

namespace hpt::console {

/// The ImageAnnotations of one blob set (complex-image pixels). Each blob is circled and
/// labelled. With a full TOB state of the same image (`tob`, status kTobFull) the sources A, B, C
/// of `tob_model` are placed by the tracker's pose c_g (X_C_G, eq. 8) and projected with lens
/// distortion into both virtual views (`camera`, PsvsCamera::ProjectDistorted); each blob takes
/// the label of the nearest projection within max(5 px, its diameter), each projection at most
/// once: "A-L" (source A, left view) ... "C-R", outlined red (A), green (B), blue (C). A blob left
/// over, or every blob without such a state, is labelled by scan line as before: the two blobs of
/// one row (within 3 px) are the two views of one source, the left view at larger u ("L1", "R1"
/// ...), an unpaired one "?". With `desired_C_mm` (the PBVS's desired point D in C, mm: (offset
/// x, offset y, zcamera_offset + offset z)), D is drawn in both views as a cross (LINE_LIST
/// points) labelled "D-L" and "D-R". Nothing throws; a point behind a view is left out.
nlohmann::json BlobAnnotations(const msg::BlobSet& blobs, const msg::TobState* tob, const models::PsvsCamera& camera,
                               const models::TobModel& tob_model, const std::optional<Eigen::Vector3d>& desired_C_mm);

/// The taught path as a foxglove.SceneUpdate in W (m, Foxglove's unit), one entity "taught_path":
/// - a line strip per segment (PathPoint.segment), in path order: a break shows as a gap;
/// - per vector, in path order, a sphere primitive that is the 2-sigma ellipsoid of its position
///   (PathPoint.cov_w, the position block in mm^2): oriented along the block's principal axes
///   (the eigenvectors, a right-handed frame), `size` its diameters, 4 sigma along each axis, m;
///   size zero where the block is zero (unknown) or not positive semi-definite;
/// - per break (PathBreak, by number) a text at the first vector after it, or at the last one for
///   a break at the end: "break N: <reason>" (path_store::BreakReasonName), "(open)" while open.
/// The entity's metadata: "segments" (each vector's segment, a JSON array as text) and
/// "ellipsoids" ("2 sigma"). Its timestamp is the newest vector's stamp. An empty path gives an
/// entity with no primitives. Nothing throws.
nlohmann::json TaughtPathScene(const std::map<std::uint32_t, msg::PathPoint>& path,
                               const std::map<std::uint32_t, msg::PathBreak>& breaks);

struct BridgeConfig {
  /// Topic patterns to forward (fnmatch), as the recorder's.
  std::vector<std::string> allow = {"hpt/*"};
  std::vector<std::string> deny;
  /// Appended to every topic name (tests isolate themselves this way); "" in production.
  std::string topic_suffix;
  /// How long a parameter change or a service waits for the components' report, s (> 0).
  double set_timeout_s = 2.0;
  /// Folder that the path/save service writes to when the request names none.
  std::string save_directory = "out/console";
  /// header.source_id of the console's requests.
  std::uint32_t requester_id = 7;
  /// The PSVS calibration and the TOB model the blob labels and D are projected with
  /// (BlobAnnotations); the session's own (`--calibration`, `--tob`), defaults otherwise.
  models::PsvsCameraConfig camera;
  models::TobModelConfig tob;
  Status Validate() const;
};

class ConsoleBridge final : public ConsoleHandler {
 public:
  /// Errors: an invalid config (kInvalidConfig), the request writers refused by the participant.
  static Expected<std::unique_ptr<ConsoleBridge>> Create(std::shared_ptr<framework::Participant> participant,
                                                         const BridgeConfig& config);
  ~ConsoleBridge() override;

  /// Adds the derived channels and the services to `server` and starts discovery. Call once,
  /// before Poll(); `server` must outlive the bridge's readers (Detach() or destruction).
  void Attach(ConsoleServer* server);
  /// Stops every reader (their handlers have returned when it returns).
  void Detach();
  /// Subscribes to newly discovered topics; publishes the summary and the path when changed.
  void Poll();

  std::vector<Parameter> GetParameters(const std::vector<std::string>& names) override;
  Expected<std::vector<Parameter>> SetParameters(const std::vector<Parameter>& parameters) override;
  Expected<std::string> CallService(std::uint32_t service_id, const std::string& request) override;
  nlohmann::json StatsJson() override;

  /// Topics forwarded so far (with suffix).
  std::vector<std::string> forwarded_topics() const;

 private:
  struct Forward {
    std::string topic;  // with suffix
    std::string base;   // without
    std::string type_name;
    std::uint32_t channel = 0;
    std::unique_ptr<framework::RawSubscriber> reader;
    std::uint64_t received = 0;
  };
  ConsoleBridge(std::shared_ptr<framework::Participant> participant, BridgeConfig config);
  void Subscribe(const framework::DiscoveredEndpoint& e);
  void OnSample(Forward* f, std::span<const std::uint8_t> cdr, const framework::SampleMeta& meta);
  void OnImage(const msg::ComplexImageVga& image, std::uint64_t now_ns);
  void OnBlobs(const msg::BlobSet& blobs, std::uint64_t now_ns);
  void OnTob(const msg::TobState& tob, std::uint64_t now_ns);
  void OnExtractorApplied(const msg::ExtractorSettings& s);
  void OnControllerApplied(const msg::ControllerSettings& s);
  void PublishJson(std::uint32_t channel, std::uint64_t now_ns, const nlohmann::json& j);
  std::vector<Parameter> ParametersLocked() const;  // mutex_ held
  Status RequestExtractor(const std::vector<Parameter>& changes, std::unique_lock<std::mutex>& lock);
  Status RequestController(const std::vector<Parameter>& changes, std::unique_lock<std::mutex>& lock);
  Expected<std::string> SavePath(const std::string& directory);
  // The header of a command the console sends (recorder, session): its own sequence, now, the
  // console's requester id.
  msg::Header CommandHeader();
  // True when a reader other than the console's own forwarding reader matches `writer` (of the
  // topic `base`, without the suffix).
  bool HasListener(const framework::RawPublisher& writer, const std::string& base);

  void PublishBlobs(const msg::BlobSet& blobs, const std::optional<msg::TobState>& tob, std::uint64_t now_ns);

  std::shared_ptr<framework::Participant> participant_;
  const BridgeConfig config_;
  std::optional<models::PsvsCamera> camera_;
  std::optional<models::TobModel> tob_model_;
  recorder::TopicFilter filter_;
  ConsoleServer* server_ = nullptr;
  std::unique_ptr<framework::RawPublisher> extractor_request_;
  std::unique_ptr<framework::RawPublisher> controller_request_;
  std::unique_ptr<framework::RawPublisher> recorder_command_;
  std::unique_ptr<framework::RawPublisher> session_command_;
  std::uint32_t ch_image_ = 0, ch_blobs_ = 0, ch_frames_ = 0, ch_path_ = 0, ch_state_ = 0;

  mutable std::mutex mutex_;  // everything below
  std::condition_variable reported_;
  std::deque<framework::DiscoveredEndpoint> pending_;
  std::vector<std::unique_ptr<Forward>> forwards_;
  std::optional<msg::ExtractorSettings> extractor_applied_;
  std::optional<msg::ControllerSettings> pbvs_applied_;
  std::optional<msg::ControllerSettings> store_applied_;
  std::uint64_t extractor_request_seq_ = 0;
  std::uint64_t controller_request_seq_ = 0;
  std::uint64_t command_seq_ = 0;
  std::optional<msg::TobState> tob_;
  std::optional<msg::ControllerStatus> status_;
  std::optional<msg::RobotState> robot_;
  std::map<std::uint32_t, msg::PathPoint> path_;    // by index
  std::map<std::uint32_t, msg::PathBreak> breaks_;  // by number, the latest sample of each
  bool path_changed_ = false;
  std::optional<msg::BlobSet> pending_blobs_;  // the newest blob set, until its TOB state comes
  std::deque<msg::TobState> recent_tobs_;     // the last 4, for a blob set that comes after its state
  bool tob_seen_ = false;
  std::uint64_t images_ = 0;
  std::optional<std::uint64_t> last_image_seq_;
  std::uint64_t image_seq_gaps_ = 0;  // images missing between received ones (header seq)
  std::uint64_t blob_sets_ = 0;
  std::deque<std::uint64_t> image_times_ns_;                      // arrivals of the last 2 s
  std::deque<std::pair<std::uint64_t, double>> loop_latency_ms_;  // (arrival, capture -> CORRECTION) of the last 60 s
  std::uint64_t decode_errors_ = 0;
  std::string last_decode_error_;
};

}  // namespace hpt::console
