#include "hpt/psvs_grabber/frame_source.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace hpt::psvs_grabber {

namespace {

std::string TypeName(const cv::Mat& m) {
  return std::to_string(m.channels()) + " channel(s) of depth " + std::to_string(m.depth()) +
         (m.depth() == CV_8U ? " (8-bit)" : m.depth() == CV_16U ? " (16-bit)" : "");
}

// 8-bit grey, or an error naming what the image is.
Expected<cv::Mat> ToMono8(cv::Mat img, const std::string& what) {
  if (img.empty()) return MakeError(ErrorCode::kInvalidArgument, what + ": empty frame");
  if (img.depth() != CV_8U) {
    return MakeError(ErrorCode::kInvalidArgument, what + ": encoding is " + TypeName(img) + ", expected 8-bit grey");
  }
  try {
    if (img.channels() == 3) {
      cv::Mat grey;
      cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
      return grey;
    }
    if (img.channels() == 4) {
      cv::Mat grey;
      cv::cvtColor(img, grey, cv::COLOR_BGRA2GRAY);
      return grey;
    }
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kInternal, what + ": colour conversion failed: " + e.msg);
  }
  if (img.channels() != 1) {
    return MakeError(ErrorCode::kInvalidArgument, what + ": encoding is " + TypeName(img) + ", expected 8-bit grey");
  }
  return img;
}

class ImageFolderSource final : public FrameSource {
 public:
  ImageFolderSource(std::filesystem::path folder, std::vector<std::filesystem::path> files, double rate_hz)
      : folder_(std::move(folder)), files_(std::move(files)), rate_hz_(rate_hz) {}

  Expected<std::optional<Frame>> Next() override {
    if (next_ >= files_.size()) return std::optional<Frame>{};
    // A bad file is reported once and skipped: the next call reads the following file.
    const std::size_t index = next_++;
    const auto& path = files_[index];
    cv::Mat img;
    try {
      img = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
      return MakeError(ErrorCode::kIoError, path.string() + ": cannot decode image: " + e.msg);
    }
    if (img.empty()) return MakeError(ErrorCode::kIoError, path.string() + ": cannot read or decode image");
    HPT_ASSIGN_OR_RETURN(cv::Mat grey, ToMono8(img, path.string()));
    Frame f;
    f.image = std::move(grey);
    f.index = static_cast<std::int64_t>(index);
    f.stamp_ns = SecondsToNs(static_cast<double>(index) / rate_hz_);
    f.origin = path.string();
    return std::optional<Frame>(std::move(f));
  }

  std::string Describe() const override {
    return "image folder " + folder_.string() + " (" + std::to_string(files_.size()) + " files)";
  }

 private:
  std::filesystem::path folder_;
  std::vector<std::filesystem::path> files_;
  double rate_hz_;
  std::size_t next_ = 0;
};

class CaptureSource final : public FrameSource {
 public:
  CaptureSource(std::unique_ptr<cv::VideoCapture> cap, std::string origin, bool live)
      : cap_(std::move(cap)), origin_(std::move(origin)), live_(live) {}

  Expected<std::optional<Frame>> Next() override {
    cv::Mat img;
    double pos_ms = 0.0;
    try {
      if (!cap_->read(img)) {
        if (live_) return MakeError(ErrorCode::kIoError, origin_ + ": no frame from the device (frame " + std::to_string(index_) + ")");
        return std::optional<Frame>{};
      }
      pos_ms = cap_->get(cv::CAP_PROP_POS_MSEC);
    } catch (const cv::Exception& e) {
      return MakeError(ErrorCode::kIoError, origin_ + ": read failed at frame " + std::to_string(index_) + ": " + e.msg);
    }
    HPT_ASSIGN_OR_RETURN(cv::Mat grey, ToMono8(img, origin_ + " frame " + std::to_string(index_)));
    Frame f;
    f.image = std::move(grey);
    f.index = index_++;
    f.stamp_ns = live_ ? MonotonicNowNs() : SecondsToNs(pos_ms / 1000.0);
    f.origin = origin_;
    return std::optional<Frame>(std::move(f));
  }

  std::string Describe() const override { return (live_ ? "camera " : "video file ") + origin_; }

 private:
  std::unique_ptr<cv::VideoCapture> cap_;
  std::string origin_;
  bool live_;
  std::int64_t index_ = 0;
};

bool IsImageFile(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff" ||
         ext == ".pgm";
}

}  // namespace

Status CheckComplexImage(const cv::Mat& image, int width, int height, std::string_view what) {
  const std::string w(what);
  if (image.empty()) return MakeError(ErrorCode::kInvalidArgument, w + ": empty frame");
  if (image.type() != CV_8UC1) {
    return MakeError(ErrorCode::kInvalidArgument, w + ": encoding is " + TypeName(image) + ", expected mono8");
  }
  if (image.cols != width || image.rows != height) {
    return MakeError(ErrorCode::kInvalidArgument, w + ": size is " + std::to_string(image.cols) + "x" +
                                                      std::to_string(image.rows) + " px, expected " +
                                                      std::to_string(width) + "x" + std::to_string(height));
  }
  return Ok();
}

Status CheckImageFields(std::uint32_t width, std::uint32_t height, std::uint32_t encoding, std::size_t data_bytes,
                        int expected_width, int expected_height, std::uint32_t mono8_code, std::string_view what) {
  const std::string w(what);
  if (encoding != mono8_code) {
    return MakeError(ErrorCode::kInvalidArgument, w + ": encoding " + std::to_string(encoding) + " is not mono8 (" +
                                                      std::to_string(mono8_code) + ")");
  }
  if (static_cast<int>(width) != expected_width || static_cast<int>(height) != expected_height) {
    return MakeError(ErrorCode::kInvalidArgument, w + ": size is " + std::to_string(width) + "x" + std::to_string(height) +
                                                      " px, expected " + std::to_string(expected_width) + "x" +
                                                      std::to_string(expected_height));
  }
  if (data_bytes != static_cast<std::size_t>(width) * height || data_bytes == 0) {
    return MakeError(ErrorCode::kInvalidArgument, w + ": " + std::to_string(data_bytes) + " data bytes for a " +
                                                      std::to_string(width) + "x" + std::to_string(height) + " image");
  }
  return Ok();
}

Expected<std::unique_ptr<FrameSource>> OpenImageFolder(const std::filesystem::path& folder, double frame_rate_hz) {
  if (!(frame_rate_hz > 0.0)) {
    return MakeError(ErrorCode::kInvalidArgument, "frame_rate_hz: " + std::to_string(frame_rate_hz) + " must be > 0");
  }
  std::error_code ec;
  if (!std::filesystem::exists(folder, ec)) {
    return MakeError(ErrorCode::kNotFound, "image folder " + folder.string() + " does not exist");
  }
  if (!std::filesystem::is_directory(folder, ec)) {
    return MakeError(ErrorCode::kInvalidArgument, folder.string() + " is not a folder");
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    if (entry.is_regular_file() && IsImageFile(entry.path())) files.push_back(entry.path());
  }
  if (ec) return MakeError(ErrorCode::kIoError, "cannot list " + folder.string() + ": " + ec.message());
  if (files.empty()) {
    return MakeError(ErrorCode::kInvalidArgument, "image folder " + folder.string() + " holds no PNG/JPEG images");
  }
  std::sort(files.begin(), files.end());
  return std::unique_ptr<FrameSource>(new ImageFolderSource(folder, std::move(files), frame_rate_hz));
}

Expected<std::unique_ptr<FrameSource>> OpenVideoFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return MakeError(ErrorCode::kNotFound, "video file " + path.string() + " does not exist");
  }
  auto cap = std::make_unique<cv::VideoCapture>();
  try {
    if (!cap->open(path.string(), cv::CAP_ANY)) {
      return MakeError(ErrorCode::kIoError, "video file " + path.string() + " cannot be opened as a video");
    }
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kIoError, "video file " + path.string() + ": " + e.msg);
  }
  return std::unique_ptr<FrameSource>(new CaptureSource(std::move(cap), path.string(), false));
}

Expected<std::unique_ptr<FrameSource>> OpenV4l2Camera(const std::string& device_path, int width, int height) {
  struct stat st {};
  if (::stat(device_path.c_str(), &st) != 0) {
    if (errno == ENOENT) return MakeError(ErrorCode::kNotFound, "camera device " + device_path + " does not exist");
    return MakeError(ErrorCode::kIoError, "camera device " + device_path + ": " + std::strerror(errno));
  }
  if (!S_ISCHR(st.st_mode)) {
    return MakeError(ErrorCode::kInvalidArgument, "camera device " + device_path + " is not a character device");
  }
  const int fd = ::open(device_path.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) {
    const int err = errno;
    if (err == EACCES || err == EPERM) {
      return MakeError(ErrorCode::kPermissionDenied, "camera device " + device_path + ": permission denied");
    }
    return MakeError(ErrorCode::kIoError, "camera device " + device_path + " cannot be opened: " + std::strerror(err));
  }
  v4l2_capability caps{};
  const int rc = ::ioctl(fd, VIDIOC_QUERYCAP, &caps);
  ::close(fd);
  if (rc != 0) {
    return MakeError(ErrorCode::kInvalidArgument, "camera device " + device_path + " is not a V4L2 device (VIDIOC_QUERYCAP failed)");
  }
  const std::uint32_t dev_caps = (caps.capabilities & V4L2_CAP_DEVICE_CAPS) ? caps.device_caps : caps.capabilities;
  if (!(dev_caps & V4L2_CAP_VIDEO_CAPTURE)) {
    return MakeError(ErrorCode::kInvalidArgument, "camera device " + device_path + " is not a video capture device");
  }
  auto cap = std::make_unique<cv::VideoCapture>();
  try {
    if (!cap->open(device_path, cv::CAP_V4L2)) {
      return MakeError(ErrorCode::kIoError, "camera device " + device_path + " cannot be opened by OpenCV's V4L2 back end");
    }
    cap->set(cv::CAP_PROP_FRAME_WIDTH, width);
    cap->set(cv::CAP_PROP_FRAME_HEIGHT, height);
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kIoError, "camera device " + device_path + ": " + e.msg);
  }
  return std::unique_ptr<FrameSource>(new CaptureSource(std::move(cap), device_path, true));
}

}  // namespace hpt::psvs_grabber
