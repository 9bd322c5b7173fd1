#pragma once
/// @file
/// A deliberately plain blob measurement for the vision tests, independent of the project's
/// blob extractor: threshold, 8-connected components (OpenCV), then per component the mean of
/// its thresholded pixels (the paper's binary centroid) and the grey-weighted centroid of
/// (I - background) over its bounding box grown by `margin_px` (so that the blurred edge is
/// weighted whole, not cut at the threshold).

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <vector>

namespace hpt::testing {

struct SimpleBlob {
  double u_px = 0, v_px = 0;            ///< binary centroid
  double u_grey_px = 0, v_grey_px = 0;  ///< grey-weighted centroid
  double area_px = 0;                   ///< thresholded pixels
};

inline std::vector<SimpleBlob> SimpleCentroids(const cv::Mat& mono8, int threshold_dn, double background_dn,
                                               int margin_px = 3, int min_area_px = 8) {
  cv::Mat bin, labels, stats, centroids;
  cv::threshold(mono8, bin, threshold_dn, 255, cv::THRESH_BINARY);
  const int n = cv::connectedComponentsWithStats(bin, labels, stats, centroids, 8, CV_32S);
  std::vector<SimpleBlob> out;
  for (int k = 1; k < n; ++k) {
    const int area = stats.at<int>(k, cv::CC_STAT_AREA);
    if (area < min_area_px) continue;
    SimpleBlob b;
    b.area_px = area;
    b.u_px = centroids.at<double>(k, 0);
    b.v_px = centroids.at<double>(k, 1);
    const int u0 = std::max(0, stats.at<int>(k, cv::CC_STAT_LEFT) - margin_px);
    const int v0 = std::max(0, stats.at<int>(k, cv::CC_STAT_TOP) - margin_px);
    const int u1 = std::min(mono8.cols - 1, stats.at<int>(k, cv::CC_STAT_LEFT) + stats.at<int>(k, cv::CC_STAT_WIDTH) - 1 + margin_px);
    const int v1 = std::min(mono8.rows - 1, stats.at<int>(k, cv::CC_STAT_TOP) + stats.at<int>(k, cv::CC_STAT_HEIGHT) - 1 + margin_px);
    double s = 0, su = 0, sv = 0;
    for (int v = v0; v <= v1; ++v) {
      const unsigned char* row = mono8.ptr<unsigned char>(v);
      for (int u = u0; u <= u1; ++u) {
        const double w = row[u] - background_dn;
        s += w;
        su += w * u;
        sv += w * v;
      }
    }
    b.u_grey_px = su / s;
    b.v_grey_px = sv / s;
    out.push_back(b);
  }
  return out;
}

}  // namespace hpt::testing
