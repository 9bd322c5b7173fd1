#pragma once
/// @file
/// Line plots written as PNG with OpenCV drawing (no plotting library): the demo's Figures 7-9
/// style graphs (y vs x, z vs y, angles and errors along the path). Each panel's axes are fitted
/// to its data with a margin and get "nice" ticks (1, 2, 5 x 10^k) in the data's units. A spatial
/// projection keeps one scale on both axes (the path's shape) unless that would leave the data a
/// sliver; then the axes get separate scales and the title says by how much the narrow one is
/// stretched (FitAxes). Series are told apart by colour, line style and markers, with a legend;
/// horizontal bands (an error target, say) can be drawn under them. OpenCV exceptions are caught
/// and returned as kIoError naming the file.

#include <filesystem>
#include <string>
#include <vector>

#include "hpt/core/expected.h"

namespace hpt::demo {

/// How a series' points are joined.
enum class LineStyle {
  kSolid,
  kDashed,  ///< 10 px dashes, 6 px gaps, measured along the drawn line
  kDotted,  ///< 2 px dots every 6 px
  kNone,    ///< markers only
};

/// One curve: points (x[i], y[i]) joined by lines; colour as B, G, R (0-255). A non-finite
/// point is not drawn and breaks the line there (a gap: a break between path segments).
struct Series {
  std::string name;  ///< legend text; empty: not in the legend (the second edge of an envelope)
  std::vector<double> x, y;
  int b = 0, g = 0, r = 0;
  int thickness = 1;  ///< line width, px
  LineStyle style = LineStyle::kSolid;
  int marker_radius_px = 0;  ///< > 0: a filled dot of this radius at each point
};

/// A horizontal band between two values of the y axis (a target: |error| <= 0.1 mm).
struct Band {
  std::string name;      ///< legend text
  double lo = 0, hi = 0; ///< y values, lo < hi
  int b = 0, g = 0, r = 0;
  bool filled = true;    ///< true: a light fill between lo and hi; false: dashed lines at lo and hi
  bool fit = true;       ///< widen the y axis to show the band; false: the legend says so when it lies beyond the axis
};

/// The narrow extent's least share of its axis under an equal scale (Panel::equal_scale).
inline constexpr double kSliverFraction = 0.25;

/// One panel of a figure.
struct Panel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  /// A spatial projection: the same units per pixel on both axes (the path's shape), unless the
  /// data's narrow extent would then fill less than kSliverFraction of its axis; then each axis
  /// is fitted alone and the stretched axis's label says by how much.
  bool equal_scale = false;
  std::vector<Band> bands{};  ///< drawn under the series
  bool y_symmetric = false;  ///< y axis symmetric about 0 (an error plot)
};

/// The fitted axes of a panel.
struct AxesFit {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;  ///< axis ranges, data units
  bool equal_scale = false;               ///< same units per pixel on both axes
  /// Units per pixel along x over units per pixel along y: 1 with an equal scale; > 1 when y is
  /// stretched (drawn larger than x), < 1 when x is.
  double y_stretch = 1.0;
};

/// Fits the axes of `panel` to its series (and its bands with fit = true) for a plotting area of
/// `width_px` x `height_px`, with a 5 % margin on each side (a flat series gets a small span
/// about its value).
AxesFit FitAxes(const Panel& panel, int width_px, int height_px);

/// Draws `panels` stacked vertically (each width x panel_height px) into one PNG file.
Status WritePlotPng(const std::filesystem::path& file, const std::vector<Panel>& panels, int width = 1000,
                    int panel_height = 420);

}  // namespace hpt::demo
