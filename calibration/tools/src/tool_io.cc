#include "hpt/calib/tool_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hpt/core/config.h"

namespace hpt::calib {
namespace {

std::string Trim(std::string s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

bool IsNumber(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return false;
  if (out) *out = v;
  return std::isfinite(v);
}

}  // namespace

Expected<std::vector<std::filesystem::path>> ListImages(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    return MakeError(ErrorCode::kNotFound, "image folder " + dir.string() + " does not exist or is not a folder");
  }
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff")
      out.push_back(e.path());
  }
  if (out.empty()) return MakeError(ErrorCode::kInvalidArgument, "image folder " + dir.string() + " holds no image");
  std::sort(out.begin(), out.end());
  return out;
}

Expected<cv::Mat> ReadGreyImage(const std::filesystem::path& path) {
  cv::Mat img;
  try {
    img = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kIoError, "image " + path.string() + " cannot be read: " + e.what());
  }
  if (img.empty()) return MakeError(ErrorCode::kIoError, "image " + path.string() + " cannot be read or decoded");
  return img;
}

Expected<std::vector<CsvRow>> ReadCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return MakeError(ErrorCode::kNotFound, "CSV file " + path.string() + " cannot be opened");
  std::vector<CsvRow> rows;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (Trim(line).empty() || Trim(line)[0] == '#') continue;
    CsvRow row;
    row.line = n;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) row.fields.push_back(Trim(f));
    if (rows.empty() && n == 1) {
      // A header: no field parses as a number.
      bool any = false;
      for (const auto& x : row.fields) any |= IsNumber(x, nullptr);
      if (!any) continue;
    }
    rows.push_back(std::move(row));
  }
  if (in.bad()) return MakeError(ErrorCode::kIoError, "CSV file " + path.string() + " read failed");
  return rows;
}

Expected<Pose> ParsePose(const CsvRow& row, size_t first, const std::string& file) {
  if (row.fields.size() < first + 6) {
    return MakeError(ErrorCode::kInvalidArgument, file + ":" + std::to_string(row.line) + ": " +
                                                      std::to_string(row.fields.size()) + " fields, need " +
                                                      std::to_string(first + 6) + " (x,y,z,rx,ry,rz)");
  }
  double v[6];
  for (size_t k = 0; k < 6; ++k) {
    if (!IsNumber(row.fields[first + k], &v[k])) {
      return MakeError(ErrorCode::kInvalidArgument, file + ":" + std::to_string(row.line) + ": column " +
                                                        std::to_string(first + k + 1) + " '" + row.fields[first + k] +
                                                        "' is not a number");
    }
  }
  return MakePose(RotationExp(Eigen::Vector3d(v[3], v[4], v[5])), Eigen::Vector3d(v[0], v[1], v[2]));
}

std::string FormatPose(const Pose& X) {
  const Eigen::Vector3d t = X.translation(), r = RotationLog(X.linear());
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%.9g,%.9g,%.9g,%.12g,%.12g,%.12g", t.x(), t.y(), t.z(), r.x(), r.y(), r.z());
  return buf;
}

Status WriteYamlAtomically(const std::filesystem::path& path, const std::function<void(cv::FileStorage&)>& fill) {
  std::string text;
  try {
    cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    fill(fs);
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kInternal, "YAML for " + path.string() + " could not be built: " + e.what());
  }
  return WriteFileAtomically(path, text);
}

Status WritePngAtomically(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(".png", image, bytes)) return MakeError(ErrorCode::kInternal, "PNG encoding failed for " + path.string());
  } catch (const cv::Exception& e) {
    return MakeError(ErrorCode::kInternal, "PNG encoding failed for " + path.string() + ": " + e.what());
  }
  return WriteFileAtomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

cv::Mat PlotBars(const std::vector<double>& values, const std::string& title, const std::string& unit) {
  const int W = 640, H = 360, left = 60, bottom = 40, top = 40;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(img, title, {10, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0}, 1, cv::LINE_AA);
  double vmax = 1e-12;
  for (double v : values) vmax = std::max(vmax, v);
  vmax *= 1.15;
  const int plot_h = H - bottom - top;
  cv::line(img, {left, H - bottom}, {W - 10, H - bottom}, {0, 0, 0});
  cv::line(img, {left, top}, {left, H - bottom}, {0, 0, 0});
  for (int k = 0; k <= 4; ++k) {
    const double v = vmax * k / 4.0;
    const int y = H - bottom - static_cast<int>(plot_h * k / 4.0);
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.3g", v);
    cv::putText(img, buf, {5, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {0, 0, 0}, 1, cv::LINE_AA);
    cv::line(img, {left, y}, {W - 10, y}, {220, 220, 220});
  }
  cv::putText(img, unit, {5, top - 5}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {0, 0, 0}, 1, cv::LINE_AA);
  const int n = std::max<int>(1, static_cast<int>(values.size()));
  const double bw = (W - 10 - left) / static_cast<double>(n);
  for (int i = 0; i < static_cast<int>(values.size()); ++i) {
    const int x0 = left + static_cast<int>(i * bw + 0.15 * bw), x1 = left + static_cast<int>((i + 1) * bw - 0.15 * bw);
    const int y = H - bottom - static_cast<int>(plot_h * values[static_cast<size_t>(i)] / vmax);
    cv::rectangle(img, {x0, y}, {std::max(x0 + 1, x1), H - bottom}, {180, 110, 40}, cv::FILLED);
    if (n <= 40 || i % 5 == 0) {
      cv::putText(img, std::to_string(i), {x0, H - bottom + 15}, cv::FONT_HERSHEY_SIMPLEX, 0.3, {0, 0, 0}, 1, cv::LINE_AA);
    }
  }
  return img;
}

cv::Mat PlotScatter(const std::vector<Eigen::Vector2d>& residuals, double radius, const std::string& title) {
  const int S = 360, c = S / 2;
  cv::Mat img(S, S, CV_8UC3, cv::Scalar(255, 255, 255));
  double rmax = std::max(radius, 1e-12);
  for (const auto& r : residuals) rmax = std::max(rmax, r.norm());
  const double scale = (c - 30) / rmax;
  cv::line(img, {10, c}, {S - 10, c}, {200, 200, 200});
  cv::line(img, {c, 30}, {c, S - 10}, {200, 200, 200});
  cv::circle(img, {c, c}, static_cast<int>(radius * scale), {0, 0, 200}, 1, cv::LINE_AA);
  for (const auto& r : residuals)
    cv::circle(img, {c + static_cast<int>(r.x() * scale), c + static_cast<int>(r.y() * scale)}, 1, {180, 110, 40}, cv::FILLED);
  cv::putText(img, title, {10, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  char buf[64];
  std::snprintf(buf, sizeof(buf), "circle %.3g, full scale %.3g", radius, rmax);
  cv::putText(img, buf, {10, S - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.35, {0, 0, 200}, 1, cv::LINE_AA);
  return img;
}

cv::Mat Concatenate(const std::vector<cv::Mat>& plots) {
  int H = 0;
  for (const auto& p : plots) H = std::max(H, p.rows);
  std::vector<cv::Mat> padded;
  for (const auto& p : plots) {
    cv::Mat q;
    cv::copyMakeBorder(p, q, 0, H - p.rows, 0, 0, cv::BORDER_CONSTANT, cv::Scalar(255, 255, 255));
    padded.push_back(q);
  }
  cv::Mat out;
  cv::hconcat(padded, out);
  return out;
}

cv::Mat ToCvMatrix(const Pose& X) {
  cv::Mat m(4, 4, CV_64F);
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) m.at<double>(r, k) = X.matrix()(r, k);
  return m;
}

}  // namespace hpt::calib
