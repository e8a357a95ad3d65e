// Plots as inline SVG: line and point plots, histograms and bar charts.
//
// Consumes: plot descriptions (numbers and untrusted labels). Produces: one
// <figure> per plot: its title, an SVG drawing (a fixed viewBox that scales
// with the page's width) with labelled axes, and an HTML legend under it.
// Every label goes through Escape (report/html.h); nothing refers to
// anything outside the figure, and the same description gives the same bytes.
//
// Colours are Okabe and Ito's palette, told apart with the common colour
// vision deficiencies; lines that must be told apart without colour also
// differ in dash pattern. A series of more than kMaxPoints points is thinned
// to the first and last point and the minimum and maximum of each of
// kMaxPoints / 2 equal runs, so spikes survive and the file stays small.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace rewardc::report {

inline constexpr size_t kMaxPoints = 240;

enum class Colour : uint8_t {
  kBlue,
  kOrange,
  kGreen,
  kVermillion,
  kPurple,
  kSky,
  kYellow,
  kBlack,
  kGrey,
};
// "#0072B2", ...
const char* Hex(Colour colour);
// The n-th colour for a series without a meaning of its own (cycles).
Colour Cycle(size_t n);

enum class Style : uint8_t {
  kLine,        // solid line
  kDashed,      // dashed line
  kFaint,       // thin, light line (raw values under a smoothed one)
  kPoints,      // markers only
  kLinePoints,  // line and markers
  kStep,        // a line that holds each value until the next x
  kHistogram,   // bars: x holds the n + 1 bin edges, y the n counts
};

struct Series {
  std::string label{};           // legend entry (empty: none)
  std::vector<double> x{}, y{};  // NaN in y (or x) breaks the line
  Colour colour = Colour::kBlue;
  Style style = Style::kLine;
};

// A reference line across the plot: horizontal at y = at, or vertical.
struct RefLine {
  double at = 0.0;
  std::string label{};  // written at the line's end
  bool vertical = false;
  Colour colour = Colour::kBlack;
  bool dashed = true;
};

// A shaded horizontal band (an allowed region), lo < hi; an open side is
// +-infinity and reaches the plot's edge.
struct Band {
  double lo = 0.0, hi = 0.0;
  std::string label{};  // legend entry
};

// One marked point.
struct Mark {
  double x = 0.0, y = 0.0;
  std::string label{};  // written beside it (empty: none)
  Colour colour = Colour::kBlack;
  enum class Shape : uint8_t { kCross, kCircle, kStar } shape = Shape::kCross;
};

struct Axis {
  std::string label{};                 // with its unit, "height z (m)"
  std::optional<double> min{}, max{};  // fixed ends (otherwise the data's, padded)
  bool percent = false;                // values are shares, ticks read 0% .. 100%
  bool integer = false;                // ticks at whole numbers only (x axes)
};

struct Plot {
  std::string id{};  // the figure's id (for links), may be empty
  std::string title{};
  Axis x, y;
  std::vector<Series> series{};
  std::vector<RefLine> lines{};
  std::vector<Band> bands{};
  std::vector<Mark> marks{};
  bool equal_aspect = false;  // one unit is as long on both axes (paths in a plane)
  std::vector<std::pair<std::string, Colour>> legend_extra{};  // entries without a series
  std::string note{};                                          // a line of text under the legend
};

// The <figure> of a plot.
std::string RenderPlot(const Plot& plot);

// Bars for categories (rounds, goals), stacked when there are several stacks.
struct BarChart {
  std::string id{};
  std::string title{};
  std::string x_label{}, y_label{};
  std::vector<std::string> categories{};  // one bar (stack) each, left to right
  struct Stack {
    std::string label{};  // legend entry
    Colour colour = Colour::kBlue;
    std::vector<double> values{};  // one per category (NaN: nothing drawn)
  };
  std::vector<Stack> stacks{};
  std::vector<Colour> colours{};     // per category, overriding the stack colour (one stack)
  std::vector<std::string> notes{};  // per category, written above the bar ("best", "×")
  std::vector<bool> highlight{};     // per category: a thick outline
  bool percent = false;              // values are shares in [0, 1]
  std::vector<RefLine> lines{};      // horizontal reference lines
  std::vector<std::pair<std::string, Colour>> legend_extra{};
  std::string note{};
};

std::string RenderBars(const BarChart& chart);

// Tick positions for [lo, hi]: about `count` round numbers (1, 2 or 5 x 10^k apart).
std::vector<double> Ticks(double lo, double hi, int count);

// The indices a series of n points keeps (see kMaxPoints), in order.
std::vector<size_t> Thin(const std::vector<double>& y, size_t max_points = kMaxPoints);

}  // namespace rewardc::report
