// The GigE Vision source through Aravis 0.8 (GLib / GObject). Only this file includes Aravis.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <arv.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "hpt/psvs_grabber/gige_vision_source.h"

namespace hpt::psvs_grabber {

namespace {

// GigE Vision bootstrap register: Control Channel Privilege; bits of the controlling host.
constexpr guint64 kCcpRegister = 0x0A00;
constexpr guint32 kCcpControlBits = 0x3;  // exclusive access | control access
constexpr guint16 kGvcpPort = 3956;

// The message of a GError, which is then freed.
std::string Take(GError** err) {
  if (err == nullptr || *err == nullptr) return "unknown error";
  std::string m = (*err)->message != nullptr ? (*err)->message : "unknown error";
  g_clear_error(err);
  return m;
}

// The local address the routing table uses toward `dst` (a connected UDP socket sends nothing).
Expected<std::string> RouteSourceAddress(const std::string& dst) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return MakeError(ErrorCode::kIoError, "socket: " + std::string(std::strerror(errno)));
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(kGvcpPort);
  ::inet_pton(AF_INET, dst.c_str(), &sa.sin_addr);
  sockaddr_in local{};
  socklen_t len = sizeof(local);
  std::string error;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof(sa)) != 0) {
    error = "no route to " + dst + ": " + std::strerror(errno);
  } else if (::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &len) != 0) {
    error = "getsockname: " + std::string(std::strerror(errno));
  }
  ::close(fd);
  if (!error.empty()) return MakeError(ErrorCode::kNotFound, error);
  char text[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &local.sin_addr, text, sizeof(text));
  return std::string(text);
}

std::string Num(double v) { return ValueToString(v); }

class AravisSource final : public GigeVisionSource {
 public:
  explicit AravisSource(const GigeVisionConfig& config) : config_(config), clock_(config.clock) {}
  ~AravisSource() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      CloseLocked(true);
    }
    for (Reaper& r : reapers_) r.thread.join();
  }

  Status OpenFirst() {
    std::lock_guard<std::mutex> lock(mutex_);
    return OpenLocked();
  }

  Expected<std::optional<Frame>> Next() override;
  Status SoftwareTrigger() override;
  GigeVisionStats stats() const override;
  bool connected() const override { return connected_.load(); }
  std::string Describe() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return NameLocked();
  }

 private:
  static void OnControlLost(ArvDevice*, gpointer self) {
    static_cast<AravisSource*>(self)->control_lost_ = true;
  }
  std::string NameLocked() const {
    std::string id = identity_.empty() ? config_.device_id : identity_;
    std::string where = address_.empty() ? config_.address : address_;
    std::string s = "GigE Vision camera";
    if (!id.empty()) s += " '" + id + "'";
    if (!where.empty()) s += " at " + where;
    if (id.empty() && where.empty()) s += " (first found)";
    return s;
  }
  Status OpenLocked();
  Status ConfigureLocked(ArvCamera* cam);
  void CloseLocked(bool reachable);
  Status ReconnectLocked(std::unique_lock<std::mutex>* lock);
  bool ProbeLocked(std::string* why);
  void AddStreamInfosLocked(ArvStream* stream, GigeVisionStats* s) const;
  void NoteFrameIdLocked(std::uint64_t id);
  Error Err(ErrorCode code, const std::string& what) const { return MakeError(code, NameLocked() + ": " + what); }

  const GigeVisionConfig config_;
  mutable std::mutex mutex_;
  ArvCamera* camera_ = nullptr;
  ArvStream* stream_ = nullptr;
  gulong lost_handler_ = 0;
  std::atomic<bool> control_lost_{false};
  std::atomic<bool> connected_{false};
  std::atomic<bool> reopening_{false};  // a reconnect attempt holds mutex_ (GVCP retries)
  std::string identity_;  // serial number (or DeviceID) of the camera opened
  std::string address_;   // its address
  double exposure_us_ = 0.0;
  GigeVisionStats totals_;  // closed streams' Aravis counters and this source's own
  DeviceClockMapper clock_;
  std::uint64_t last_frame_id_ = 0;
  bool have_frame_id_ = false;
  std::int64_t index_ = 0;
  TimeNs next_attempt_ns_ = 0;
  std::uint64_t attempts_ = 0;
  // Releasing a vanished camera's stream and device runs Aravis's GVCP farewells (stream
  // channel closed, control left) into silence, each through its retries (about 5 s apiece on
  // 0.8.26): that happens on these threads, so that Next() reports the vanish at once.
  struct Reaper {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  std::vector<Reaper> reapers_;
};

Status AravisSource::OpenLocked() {
  GError* err = nullptr;
  ArvCamera* cam = nullptr;
  identity_.clear();
  address_ = config_.address;
  if (!config_.address.empty()) {
    std::string iface = config_.interface_address;
    if (iface.empty()) {
      auto route = RouteSourceAddress(config_.address);
      if (!route) return Err(ErrorCode::kNotFound, route.error().message);
      iface = *route;
    }
    GInetAddress* ia = g_inet_address_new_from_string(iface.c_str());
    GInetAddress* da = g_inet_address_new_from_string(config_.address.c_str());
    ArvDevice* dev = arv_gv_device_new(ia, da, &err);
    g_object_unref(ia);
    g_object_unref(da);
    if (dev == nullptr) return Err(ErrorCode::kNotFound, "does not answer (interface " + iface + "): " + Take(&err));
    cam = arv_camera_new_with_device(dev, &err);
    g_object_unref(dev);  // the camera holds its own reference
    if (cam == nullptr) return Err(ErrorCode::kIoError, "cannot be opened: " + Take(&err));
  } else {
    arv_update_device_list();
    std::string id = config_.device_id;
    if (id.empty()) {
      if (arv_get_n_devices() == 0) return Err(ErrorCode::kNotFound, "discovery found no camera");
      id = arv_get_device_id(0);
    }
    cam = arv_camera_new(id.c_str(), &err);
    if (cam == nullptr) return Err(ErrorCode::kNotFound, "not found by discovery: " + Take(&err));
    if (arv_camera_is_gv_device(cam)) {
      GSocketAddress* sa = arv_gv_device_get_device_address(ARV_GV_DEVICE(arv_camera_get_device(cam)));
      if (sa != nullptr) {
        GInetAddress* ia = g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(sa));
        gchar* text = g_inet_address_to_string(ia);
        address_ = text;
        g_free(text);
      }
    }
  }
  // Who it is.
  const char* serial = arv_camera_get_device_serial_number(cam, nullptr);
  const char* dev_id = arv_camera_get_device_id(cam, nullptr);
  const char* vendor = arv_camera_get_vendor_name(cam, nullptr);
  const char* model = arv_camera_get_model_name(cam, nullptr);
  const std::string s_serial = serial ? serial : "", s_id = dev_id ? dev_id : "";
  const std::string full = std::string(vendor ? vendor : "") + "-" + (model ? model : "") + "-" + s_serial;
  identity_ = !s_serial.empty() ? s_serial : s_id;
  if (!config_.device_id.empty() && config_.device_id != s_serial && config_.device_id != s_id &&
      config_.device_id != full) {
    const std::string wanted = config_.device_id;
    g_object_unref(cam);
    return Err(ErrorCode::kNotFound, "device_id '" + wanted + "' does not match the camera found there ('" + full +
                                         "', serial '" + s_serial + "')");
  }
  Status st = ConfigureLocked(cam);
  if (!st) {
    g_object_unref(cam);
    return st;
  }
  // The stream: plain sockets, a socket buffer of the payload's size, packet resend.
  if (arv_camera_is_gv_device(cam)) arv_camera_gv_set_stream_options(cam, ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
  ArvStream* stream = arv_camera_create_stream(cam, nullptr, nullptr, &err);
  if (stream == nullptr) {
    g_object_unref(cam);
    return Err(ErrorCode::kIoError, "cannot open the stream: " + Take(&err));
  }
  if (ARV_IS_GV_STREAM(stream)) {
    g_object_set(stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, "packet-resend",
                 config_.packet_resend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS : ARV_GV_STREAM_PACKET_RESEND_NEVER,
                 nullptr);
  }
  const guint payload = arv_camera_get_payload(cam, &err);
  if (err != nullptr || payload == 0) {
    g_object_unref(stream);
    g_object_unref(cam);
    return Err(ErrorCode::kIoError, "cannot read the payload size: " + Take(&err));
  }
  for (int i = 0; i < config_.n_buffers; ++i) arv_stream_push_buffer(stream, arv_buffer_new_allocate(payload));
  arv_camera_set_acquisition_mode(cam, ARV_ACQUISITION_MODE_CONTINUOUS, &err);
  if (err == nullptr) arv_camera_start_acquisition(cam, &err);
  if (err != nullptr) {
    const std::string m = Take(&err);
    g_object_unref(stream);
    g_object_unref(cam);
    return Err(ErrorCode::kIoError, "cannot start acquisition: " + m);
  }
  // Aravis sizes the stream socket's receive buffer when a frame's first packet arrives, so the
  // first frame meets the system's default buffer (net.core.rmem_default, 208 KiB here), which
  // holds about 90 packets: a larger frame loses the rest. Triggered, one frame is taken and
  // dropped here; free-running, the first frame may be counted incomplete.
  if (config_.trigger == GigeTrigger::kSoftware) {
    arv_camera_software_trigger(cam, &err);
    g_clear_error(&err);
    ArvBuffer* warmup = arv_stream_timeout_pop_buffer(stream, static_cast<guint64>(config_.frame_timeout_ms) * 1000u);
    if (warmup != nullptr) {
      ++totals_.warmup_frames;
      last_frame_id_ = arv_buffer_get_frame_id(warmup);
      have_frame_id_ = true;
      arv_stream_push_buffer(stream, warmup);
    }
  }
  control_lost_ = false;
  lost_handler_ = g_signal_connect(arv_camera_get_device(cam), "control-lost", G_CALLBACK(&AravisSource::OnControlLost),
                                   this);
  camera_ = cam;
  stream_ = stream;
  connected_ = true;
  return Ok();
}

Status AravisSource::ConfigureLocked(ArvCamera* cam) {
  GError* err = nullptr;
  const auto fail = [&](ErrorCode code, const std::string& what) {
    g_clear_error(&err);
    return Err(code, what);
  };
  arv_camera_stop_acquisition(cam, nullptr);  // a camera left running by a crashed host
  if (arv_camera_is_feature_available(cam, "TriggerMode", nullptr)) {
    arv_camera_clear_triggers(cam, &err);
    if (err) return fail(ErrorCode::kIoError, "cannot clear its triggers: " + Take(&err));
  }
  // Region and pixel format, within the sensor (some cameras take any value and clamp later).
  gint sensor_w = 0, sensor_h = 0, w_min = 0, w_max = 0, h_min = 0, h_max = 0;
  arv_camera_get_sensor_size(cam, &sensor_w, &sensor_h, nullptr);
  arv_camera_get_width_bounds(cam, &w_min, &w_max, nullptr);
  arv_camera_get_height_bounds(cam, &h_min, &h_max, nullptr);
  if (sensor_w > 0 && w_max > 0) w_max = std::min(w_max, sensor_w);
  if (sensor_h > 0 && h_max > 0) h_max = std::min(h_max, sensor_h);
  if (w_max > 0 && (config_.width_px < w_min || config_.offset_x_px + config_.width_px > w_max)) {
    return Err(ErrorCode::kInvalidArgument, "width_px x height_px " + Num(config_.width_px) + "x" + Num(config_.height_px) +
                                                " at offset_x_px " + Num(config_.offset_x_px) +
                                                " does not fit the camera's widths [" + Num(w_min) + ", " + Num(w_max) +
                                                "] px (sensor " + Num(sensor_w) + "x" + Num(sensor_h) + ")");
  }
  if (h_max > 0 && (config_.height_px < h_min || config_.offset_y_px + config_.height_px > h_max)) {
    return Err(ErrorCode::kInvalidArgument, "width_px x height_px " + Num(config_.width_px) + "x" + Num(config_.height_px) +
                                                " at offset_y_px " + Num(config_.offset_y_px) +
                                                " does not fit the camera's heights [" + Num(h_min) + ", " + Num(h_max) +
                                                "] px (sensor " + Num(sensor_w) + "x" + Num(sensor_h) + ")");
  }
  arv_camera_set_region(cam, config_.offset_x_px, config_.offset_y_px, config_.width_px, config_.height_px, &err);
  if (err) {
    return fail(ErrorCode::kInvalidArgument, "width_px x height_px " + Num(config_.width_px) + "x" +
                                                 Num(config_.height_px) + " at offset (" + Num(config_.offset_x_px) +
                                                 ", " + Num(config_.offset_y_px) + ") refused: " + Take(&err));
  }
  gint x = 0, y = 0, w = 0, h = 0;
  arv_camera_get_region(cam, &x, &y, &w, &h, &err);
  if (err) return fail(ErrorCode::kIoError, "cannot read its region: " + Take(&err));
  if (x != config_.offset_x_px || y != config_.offset_y_px || w != config_.width_px || h != config_.height_px) {
    gint sw = 0, sh = 0;
    arv_camera_get_sensor_size(cam, &sw, &sh, nullptr);
    return Err(ErrorCode::kInvalidArgument,
               "width_px x height_px " + Num(config_.width_px) + "x" + Num(config_.height_px) + " at offset (" +
                   Num(config_.offset_x_px) + ", " + Num(config_.offset_y_px) + ") became " + Num(w) + "x" + Num(h) +
                   " at (" + Num(x) + ", " + Num(y) + ") (sensor " + Num(sw) + "x" + Num(sh) + " px)");
  }
  arv_camera_set_pixel_format(cam, ARV_PIXEL_FORMAT_MONO_8, &err);
  if (err) return fail(ErrorCode::kInvalidArgument, "does not take pixel format Mono8: " + Take(&err));
  if (arv_camera_get_pixel_format(cam, nullptr) != ARV_PIXEL_FORMAT_MONO_8) {
    return Err(ErrorCode::kInvalidArgument, "does not take pixel format Mono8 (it kept " +
                                                std::string(arv_camera_get_pixel_format_as_string(cam, nullptr)
                                                                ? arv_camera_get_pixel_format_as_string(cam, nullptr)
                                                                : "?") +
                                                ")");
  }
  // Exposure.
  if (!arv_camera_is_exposure_time_available(cam, nullptr)) {
    return Err(ErrorCode::kInvalidArgument, "has no exposure time setting (exposure_us " + Num(config_.exposure_us) + ")");
  }
  if (arv_camera_is_exposure_auto_available(cam, nullptr)) arv_camera_set_exposure_time_auto(cam, ARV_AUTO_OFF, nullptr);
  double lo = 0.0, hi = 0.0;
  arv_camera_get_exposure_time_bounds(cam, &lo, &hi, &err);
  if (err) return fail(ErrorCode::kIoError, "cannot read its exposure range: " + Take(&err));
  if (config_.exposure_us < lo || config_.exposure_us > hi) {
    return Err(ErrorCode::kInvalidArgument, "exposure_us " + Num(config_.exposure_us) + " is outside the camera's range [" +
                                                Num(lo) + ", " + Num(hi) + "] us");
  }
  arv_camera_set_exposure_time(cam, config_.exposure_us, &err);
  if (err) return fail(ErrorCode::kIoError, "refused exposure_us " + Num(config_.exposure_us) + ": " + Take(&err));
  exposure_us_ = arv_camera_get_exposure_time(cam, nullptr);
  // Frame rate (it also turns the frame-start trigger off on some cameras: set it first).
  if (arv_camera_is_frame_rate_available(cam, nullptr)) {
    arv_camera_get_frame_rate_bounds(cam, &lo, &hi, &err);
    if (err) return fail(ErrorCode::kIoError, "cannot read its frame rate range: " + Take(&err));
    if (config_.frame_rate_hz < lo || config_.frame_rate_hz > hi) {
      return Err(ErrorCode::kInvalidArgument, "frame_rate_hz " + Num(config_.frame_rate_hz) +
                                                  " is outside the camera's range [" + Num(lo) + ", " + Num(hi) + "] Hz");
    }
    arv_camera_set_frame_rate(cam, config_.frame_rate_hz, &err);
    if (err) return fail(ErrorCode::kIoError, "refused frame_rate_hz " + Num(config_.frame_rate_hz) + ": " + Take(&err));
  } else if (config_.trigger == GigeTrigger::kFreeRunning) {
    return Err(ErrorCode::kInvalidArgument, "has no frame rate setting (trigger: free_running, frame_rate_hz " +
                                                Num(config_.frame_rate_hz) + ")");
  }
  // Trigger.
  if (config_.trigger == GigeTrigger::kSoftware) {
    if (!arv_camera_is_software_trigger_supported(cam, nullptr)) {
      return Err(ErrorCode::kInvalidArgument, "has no software trigger (trigger: software)");
    }
    arv_camera_set_trigger(cam, "Software", &err);
    if (err) return fail(ErrorCode::kIoError, "refused trigger: software: " + Take(&err));
  } else if (config_.trigger == GigeTrigger::kLine) {
    guint n = 0;
    const char** sources = arv_camera_dup_available_trigger_sources(cam, &n, &err);
    if (err) return fail(ErrorCode::kIoError, "cannot list its trigger sources: " + Take(&err));
    std::string list;
    bool found = false;
    for (guint i = 0; i < n; ++i) {
      if (sources[i] == nullptr) continue;
      if (config_.trigger_line == sources[i]) found = true;
      list += (list.empty() ? "" : ", ") + std::string(sources[i]);
    }
    g_free(sources);
    if (!found) {
      return Err(ErrorCode::kInvalidArgument,
                 "trigger_line '" + config_.trigger_line + "' is not one of its trigger sources (" + list + ")");
    }
    arv_camera_set_trigger(cam, config_.trigger_line.c_str(), &err);
    if (err) return fail(ErrorCode::kIoError, "refused trigger_line '" + config_.trigger_line + "': " + Take(&err));
  }
  return Ok();
}

void AravisSource::AddStreamInfosLocked(ArvStream* stream, GigeVisionStats* s) const {
  const auto get = [&](const char* name) { return static_cast<std::uint64_t>(arv_stream_get_info_uint64_by_name(stream, name)); };
  s->completed_buffers += get("n_completed_buffers");
  s->failures += get("n_failures");
  s->underruns += get("n_underruns");
  s->aravis_timeouts += get("n_timeouts");
  s->missing_frames += get("n_missing_frames");
  s->received_packets += get("n_received_packets");
  s->missing_packets += get("n_missing_packets");
  s->resend_requests += get("n_resend_requests");
  s->resent_packets += get("n_resent_packets");
}

void AravisSource::CloseLocked(bool reachable) {
  if (camera_ == nullptr) return;
  connected_ = false;
  if (lost_handler_ != 0) g_signal_handler_disconnect(arv_camera_get_device(camera_), lost_handler_);
  lost_handler_ = 0;
  if (reachable) arv_camera_stop_acquisition(camera_, nullptr);
  if (stream_ != nullptr) AddStreamInfosLocked(stream_, &totals_);
  ArvStream* stream = stream_;
  ArvCamera* camera = camera_;
  stream_ = nullptr;
  camera_ = nullptr;
  const auto release = [stream, camera] {
    if (stream != nullptr) g_object_unref(stream);  // stops its receive thread
    g_object_unref(camera);
  };
  if (reachable) {
    release();
    return;
  }
  // Join the reapers that finished (a camera that comes and goes keeps no thread per visit).
  for (auto it = reapers_.begin(); it != reapers_.end();) {
    if (it->done->load()) {
      it->thread.join();
      it = reapers_.erase(it);
    } else {
      ++it;
    }
  }
  auto done = std::make_shared<std::atomic<bool>>(false);
  reapers_.push_back(Reaper{std::thread([release, done] {
                              release();
                              *done = true;
                            }),
                            done});
}

bool AravisSource::ProbeLocked(std::string* why) {
  if (control_lost_) {
    *why = "it no longer grants this host control (Aravis's heartbeat: control lost)";
    return false;
  }
  GError* err = nullptr;
  guint32 ccp = 0;
  if (!arv_device_read_register(arv_camera_get_device(camera_), kCcpRegister, &ccp, &err)) {
    *why = "no frame for " + Num(config_.frame_timeout_ms) + " ms and its control register does not answer (" +
           Take(&err) + ")";
    return false;
  }
  if ((ccp & kCcpControlBits) == 0) {
    *why = "it no longer grants this host control (restarted, or another host took it)";
    return false;
  }
  return true;
}

Status AravisSource::ReconnectLocked(std::unique_lock<std::mutex>* lock) {
  const TimeNs now = MonotonicNowNs();
  if (now < next_attempt_ns_) {
    const TimeNs wait = std::min<TimeNs>(next_attempt_ns_ - now, config_.frame_timeout_ms * kNsPerMs);
    lock->unlock();
    std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
    lock->lock();
    if (MonotonicNowNs() < next_attempt_ns_) {
      return Err(ErrorCode::kUnavailable, "still away; next reconnect attempt in " +
                                              Num(NsToSeconds(next_attempt_ns_ - MonotonicNowNs()) * 1e3) + " ms");
    }
  }
  ++attempts_;
  have_frame_id_ = false;
  reopening_ = true;
  Status st = OpenLocked();
  reopening_ = false;
  next_attempt_ns_ = MonotonicNowNs() + config_.reconnect_interval_ms * kNsPerMs;
  if (!st) {
    return MakeError(ErrorCode::kUnavailable,
                     st.error().message + " (reconnect attempt " + std::to_string(attempts_) + ")");
  }
  attempts_ = 0;
  ++totals_.reconnects;
  totals_.clock_steps += clock_.steps();
  clock_ = DeviceClockMapper(config_.clock);  // a camera that restarted restarts its clock
  return Ok();
}

void AravisSource::NoteFrameIdLocked(std::uint64_t id) {
  if (have_frame_id_) {
    if (id > last_frame_id_) {
      const std::uint64_t gap = id - last_frame_id_ - 1;
      if (gap < 1'000'000) totals_.frame_id_gaps += gap;  // larger: the camera restarted its count
    } else if (last_frame_id_ >= 0xFF00 && last_frame_id_ <= 0xFFFF && id < 0x100) {
      totals_.frame_id_gaps += (0xFFFF - last_frame_id_) + (id - 1);  // 16-bit block id, 0 skipped
    }
  }
  last_frame_id_ = id;
  have_frame_id_ = true;
}

Expected<std::optional<Frame>> AravisSource::Next() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (camera_ == nullptr) HPT_TRY(ReconnectLocked(&lock));
  ArvStream* stream = ARV_STREAM(g_object_ref(stream_));
  const TimeNs deadline = MonotonicNowNs() + config_.frame_timeout_ms * kNsPerMs;
  lock.unlock();
  std::optional<Frame> frame;
  std::optional<Error> bad_frame;
  while (!control_lost_) {
    const TimeNs remaining = deadline - MonotonicNowNs();
    if (remaining <= 0) break;
    ArvBuffer* buf = arv_stream_timeout_pop_buffer(stream, static_cast<guint64>(remaining / 1000 + 1));
    if (buf == nullptr) break;
    const ArvBufferStatus status = arv_buffer_get_status(buf);
    lock.lock();
    NoteFrameIdLocked(arv_buffer_get_frame_id(buf));
    if (status != ARV_BUFFER_STATUS_SUCCESS) {
      ++totals_.incomplete_frames;
      lock.unlock();
      arv_stream_push_buffer(stream, buf);
      continue;
    }
    const TimeNs wall_minus_mono = WallClockOffsetNs();
    const int w = arv_buffer_get_image_width(buf), h = arv_buffer_get_image_height(buf);
    const ArvPixelFormat pf = arv_buffer_get_image_pixel_format(buf);
    size_t size = 0;
    const auto* data = static_cast<const std::uint8_t*>(arv_buffer_get_image_data(buf, &size));
    gint pad_x = 0, pad_y = 0;
    arv_buffer_get_image_padding(buf, &pad_x, &pad_y);
    const std::size_t stride = static_cast<std::size_t>(w) + static_cast<std::size_t>(std::max(0, pad_x));
    if (pf != ARV_PIXEL_FORMAT_MONO_8 || w != config_.width_px || h != config_.height_px || data == nullptr ||
        size < stride * static_cast<std::size_t>(std::max(0, h - 1)) + static_cast<std::size_t>(w)) {
      bad_frame = MakeError(ErrorCode::kInvalidArgument,
                            NameLocked() + ": frame " + std::to_string(arv_buffer_get_frame_id(buf)) + " is " + Num(w) +
                                "x" + Num(h) + " px in pixel format 0x" + [&] {
                                  char hex[16];
                                  std::snprintf(hex, sizeof(hex), "%08x", static_cast<unsigned>(pf));
                                  return std::string(hex);
                                }() + " (" + std::to_string(size) + " bytes), expected Mono8 (0x01080001) " +
                                Num(config_.width_px) + "x" + Num(config_.height_px));
      lock.unlock();
      arv_stream_push_buffer(stream, buf);
      break;
    }
    Frame f;
    f.image.create(h, w, CV_8UC1);
    for (int r = 0; r < h; ++r) std::memcpy(f.image.ptr(r), data + stride * static_cast<std::size_t>(r), static_cast<std::size_t>(w));
    f.device_stamp_ns = static_cast<TimeNs>(arv_buffer_get_timestamp(buf));
    f.received_ns = static_cast<TimeNs>(arv_buffer_get_system_timestamp(buf)) - wall_minus_mono;
    f.device_frame_id = arv_buffer_get_frame_id(buf);
    f.exposure_us = exposure_us_;
    f.stamp_ns = clock_.Map(f.device_stamp_ns, f.received_ns) + static_cast<TimeNs>(std::llround(config_.stamp_offset_us * 1e3));
    f.index = index_++;
    f.origin = NameLocked();
    ++totals_.frames;
    lock.unlock();
    arv_stream_push_buffer(stream, buf);
    frame = std::move(f);
    break;
  }
  g_object_unref(stream);
  if (frame) return frame;
  if (bad_frame) return *bad_frame;
  lock.lock();
  if (camera_ == nullptr) return Err(ErrorCode::kUnavailable, "closed");
  std::string why;
  if (!ProbeLocked(&why)) {
    ++totals_.vanished;
    const std::string name = NameLocked();
    CloseLocked(false);
    next_attempt_ns_ = MonotonicNowNs() + config_.reconnect_interval_ms * kNsPerMs;
    return MakeError(ErrorCode::kUnavailable, name + " vanished: " + why + "; reconnecting every " +
                                                  Num(config_.reconnect_interval_ms) + " ms");
  }
  ++totals_.wait_timeouts;
  return Err(ErrorCode::kTimeout,
             "no frame within " + Num(config_.frame_timeout_ms) + " ms" +
                 (config_.trigger == GigeTrigger::kSoftware ? " (trigger: software; was it triggered?)"
                  : config_.trigger == GigeTrigger::kLine ? " (trigger: line " + config_.trigger_line + ")"
                                                           : ""));
}

Status AravisSource::SoftwareTrigger() {
  // Not waiting behind a reconnect attempt, which can take Aravis's GVCP retries.
  if (reopening_) return MakeError(ErrorCode::kUnavailable, "GigE Vision camera: away (reconnecting), cannot trigger");
  std::lock_guard<std::mutex> lock(mutex_);
  if (config_.trigger != GigeTrigger::kSoftware) {
    return Err(ErrorCode::kInvalidArgument, "SoftwareTrigger needs trigger: software (the config says " +
                                                std::string(config_.trigger == GigeTrigger::kLine ? "line" : "free_running") +
                                                ")");
  }
  if (camera_ == nullptr) return Err(ErrorCode::kUnavailable, "away (vanished; reconnecting), cannot trigger");
  GError* err = nullptr;
  arv_camera_software_trigger(camera_, &err);
  if (err) return Err(ErrorCode::kIoError, "refused the software trigger: " + Take(&err));
  return Ok();
}

GigeVisionStats AravisSource::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  GigeVisionStats s = totals_;
  if (stream_ != nullptr) AddStreamInfosLocked(stream_, &s);
  s.lost_frames = s.incomplete_frames + s.frame_id_gaps;
  s.clock_steps += clock_.steps();
  return s;
}

}  // namespace

bool GigeVisionSupported() { return true; }

Expected<std::unique_ptr<GigeVisionSource>> OpenGigeVisionCamera(const GigeVisionConfig& config) {
  HPT_TRY(config.Validate());
  auto source = std::make_unique<AravisSource>(config);
  HPT_TRY(source->OpenFirst());
  return std::unique_ptr<GigeVisionSource>(std::move(source));
}

}  // namespace hpt::psvs_grabber
