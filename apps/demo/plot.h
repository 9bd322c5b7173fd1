#pragma once
/// @file
/// Line plots written as PNG with OpenCV drawing (no plotting library): the demo's Figures 7-9
/// style graphs (y vs x, z vs y, angles vs sample). Axes get "nice" ticks (1, 2, 5 x 10^k) and
/// equal scales are optional (a path's shape is kept in y vs x). OpenCV exceptions are caught
/// and returned as kIoError naming the file.

#include <filesystem>
#include <string>
#include <vector>

#include "hpt/core/expected.h"

namespace hpt::demo {

/// One curve: points (x[i], y[i]) joined by lines; colour as B, G, R (0-255).
struct Series {
  std::string name;
  std::vector<double> x, y;
  int b = 0, g = 0, r = 0;
  int thickness = 1;
};

/// One panel of a figure.
struct Panel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  bool equal_scale = false;  ///< same mm per pixel on both axes
};

/// Draws `panels` stacked vertically (each width x panel_height px) into one PNG file.
Status WritePlotPng(const std::filesystem::path& file, const std::vector<Panel>& panels, int width = 1000,
                    int panel_height = 420);

}  // namespace hpt::demo
