#include "report/plot.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "report/html.h"

namespace rewardc::report {
namespace {

// The drawing: a 480 x 300 viewBox; the plot area inside these margins.
constexpr double kWidth = 480, kHeight = 300;
constexpr double kLeft = 60, kRight = 14, kTop = 12, kBottom = 44;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Range {
  double lo = kInf, hi = -kInf;
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return lo > hi; }
};

// Maps data to the viewBox; `left` is the plot area's left edge (wider for
// long tick labels).
struct Frame {
  double x_lo, x_hi, y_lo, y_hi;
  double left = kLeft;
  double X(double x) const {
    const double t = (x - x_lo) / (x_hi - x_lo);
    return left + std::clamp(t, -0.02, 1.02) * (kWidth - left - kRight);
  }
  double Y(double y) const {
    const double t = (y - y_lo) / (y_hi - y_lo);
    return kHeight - kBottom - std::clamp(t, -0.02, 1.02) * (kHeight - kTop - kBottom);
  }
};

std::string Coord(double v) { return fmt::format("{:.1f}", v); }

// A finished range: fixed ends, the data's padded, or a unit around one value.
void Finish(Range* r, const Axis& axis, double pad) {
  if (r->empty()) *r = {0.0, 1.0};
  if (r->lo == r->hi) {
    const double d = r->lo == 0.0 ? 1.0 : std::abs(r->lo) * 0.1;
    r->lo -= d;
    r->hi += d;
  } else {
    const double d = (r->hi - r->lo) * pad;
    r->lo -= d;
    r->hi += d;
  }
  if (axis.min) r->lo = *axis.min;
  if (axis.max) r->hi = *axis.max;
  if (!(r->hi > r->lo)) r->hi = r->lo + 1.0;
}

std::string StripZeros(std::string s) {
  if (s.find('.') == std::string::npos) return s;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

std::string Minus(std::string s) {
  if (s == "-0") return "0";
  return s.size() > 1 && s[0] == '-' ? "−" + s.substr(1) : s;
}

// The label of tick v on an axis whose ticks are `step` apart.
std::string TickLabel(double v, double step, double magnitude, bool percent) {
  if (std::abs(v) < step * 1e-9) v = 0.0;
  if (percent) {
    const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step * 100) + 1e-9)));
    return fmt::format("{:.{}f}%", v * 100, std::min(decimals, 3));
  }
  if (magnitude >= 1e4) {
    const double scale = magnitude >= 1e6 ? 1e6 : 1e3;
    const char* suffix = magnitude >= 1e6 ? "M" : "k";
    const int decimals =
        std::max(0, static_cast<int>(-std::floor(std::log10(step / scale) + 1e-9)));
    const std::string s = StripZeros(fmt::format("{:.{}f}", v / scale, std::min(decimals, 6)));
    return s == "0" ? s : Minus(s) + suffix;
  }
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  return Minus(fmt::format("{:.{}f}", v, std::min(decimals, 8)));
}

// The plot area's left edge: room for the longest y tick label and the axis label.
double LeftFor(double y_lo, double y_hi, bool percent) {
  const std::vector<double> yt = Ticks(y_lo, y_hi, 5);
  const double step = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  const double magnitude = std::max(std::abs(y_lo), std::abs(y_hi));
  size_t longest = 0;
  for (double v : yt) {
    // code points, not bytes: the minus sign is three bytes
    const std::string label = TickLabel(v, step, magnitude, percent);
    size_t n = 0;
    for (unsigned char c : label) n += (c & 0xC0) != 0x80;
    longest = std::max(longest, n);
  }
  return std::clamp(26.0 + 6.6 * static_cast<double>(longest), kLeft, 140.0);
}

// Ticks at whole numbers (evaluation and round numbers).
std::vector<double> IntegerTicks(double lo, double hi, int count) {
  std::vector<double> t = Ticks(lo, hi, count);
  if (t.size() < 2 || t[1] - t[0] >= 1.0) return t;
  std::vector<double> out;
  for (double v = std::ceil(lo); v <= hi + 1e-9; v += 1.0) out.push_back(v);
  return out;
}

std::string DashOf(Style style) {
  return style == Style::kDashed ? " stroke-dasharray=\"6 4\"" : "";
}

// A legend swatch for a line style, point style or band.
std::string Swatch(Colour colour, Style style) {
  const std::string c = Hex(colour);
  if (style == Style::kPoints) {
    return fmt::format(
        "<svg class=\"sw\" viewBox=\"0 0 22 10\" aria-hidden=\"true\"><circle cx=\"11\" cy=\"5\" "
        "r=\"3.5\" fill=\"{}\"/></svg>",
        c);
  }
  if (style == Style::kHistogram) {
    return fmt::format(
        "<svg class=\"sw\" viewBox=\"0 0 22 10\" aria-hidden=\"true\"><rect x=\"3\" y=\"0\" "
        "width=\"16\" height=\"10\" fill=\"{}\"/></svg>",
        c);
  }
  return fmt::format(
      "<svg class=\"sw\" viewBox=\"0 0 22 10\" aria-hidden=\"true\"><line x1=\"1\" y1=\"5\" "
      "x2=\"21\" y2=\"5\" stroke=\"{}\" stroke-width=\"{}\"{}{}/></svg>",
      c, style == Style::kFaint ? 1 : 2.2, DashOf(style),
      style == Style::kFaint ? " stroke-opacity=\"0.45\"" : "");
}

std::string BandSwatch() {
  return "<svg class=\"sw\" viewBox=\"0 0 22 10\" aria-hidden=\"true\"><rect x=\"1\" y=\"0\" "
         "width=\"20\" height=\"10\" class=\"band\"/></svg>";
}

std::string LegendEntry(const std::string& swatch, const std::string& label) {
  return "<span>" + swatch + Escape(label) + "</span>";
}

// The axes: grid, ticks, tick labels and axis labels.
std::string Axes(const Frame& f, const Axis& x, const Axis& y, bool x_ticks) {
  std::string out;
  const double left = f.left, right = kWidth - kRight, top = kTop, bottom = kHeight - kBottom;
  const std::vector<double> yt = Ticks(f.y_lo, f.y_hi, 5);
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  const double ymag = std::max(std::abs(f.y_lo), std::abs(f.y_hi));
  for (double v : yt) {
    const double py = f.Y(v);
    out +=
        fmt::format("<path class=\"grid\" d=\"M{},{}H{}\"/>", Coord(left), Coord(py), Coord(right));
    out +=
        fmt::format("<text class=\"tk\" x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
                    Coord(left - 5), Coord(py + 4), Escape(TickLabel(v, ystep, ymag, y.percent)));
  }
  if (x_ticks) {
    const std::vector<double> xt =
        x.integer ? IntegerTicks(f.x_lo, f.x_hi, 6) : Ticks(f.x_lo, f.x_hi, 6);
    const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
    const double xmag = std::max(std::abs(f.x_lo), std::abs(f.x_hi));
    for (double v : xt) {
      const double px = f.X(v);
      out += fmt::format("<path class=\"grid\" d=\"M{},{}V{}\"/>", Coord(px), Coord(top),
                         Coord(bottom));
      out +=
          fmt::format("<text class=\"tk\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                      Coord(px), Coord(bottom + 15), Escape(TickLabel(v, xstep, xmag, x.percent)));
    }
  }
  out += fmt::format("<path class=\"ax\" d=\"M{},{}V{}H{}\"/>", Coord(left), Coord(top),
                     Coord(bottom), Coord(right));
  out += fmt::format("<text class=\"al\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                     Coord((left + right) / 2), Coord(kHeight - 6), Escape(x.label));
  out += fmt::format(
      "<text class=\"al\" transform=\"rotate(-90)\" x=\"{}\" y=\"14\" "
      "text-anchor=\"middle\">{}</text>",
      Coord(-(top + bottom) / 2), Escape(y.label));
  return out;
}

std::string Open(const std::string& id, const std::string& title) {
  std::string out =
      id.empty() ? "<figure class=\"plot\">" : "<figure class=\"plot\" id=\"" + Escape(id) + "\">";
  out += "<figcaption>" + Escape(title) + "</figcaption>";
  out += fmt::format("<svg viewBox=\"0 0 {} {}\" role=\"img\" aria-label=\"{}\">", kWidth, kHeight,
                     Escape(title));
  return out;
}

std::string Close(const std::string& legend, const std::string& note) {
  std::string out = "</svg>";
  if (!legend.empty()) out += "<div class=\"legend\">" + legend + "</div>";
  if (!note.empty()) out += "<p class=\"note\">" + Escape(note) + "</p>";
  return out + "</figure>\n";
}

std::string NoData() {
  return fmt::format("<text class=\"al\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">no data</text>",
                     kWidth / 2, kHeight / 2);
}

// A series' path in whole viewBox units (a unit is below a pixel wherever
// the page puts the plot): an absolute move to the first point of each run,
// then relative steps, the same point twice in a row written once. About a
// third of the bytes of absolute coordinates with a decimal.
struct PathWriter {
  std::string d;
  bool pen = false;    // within a run
  bool moved = false;  // the run has a step after its first point
  long x = 0, y = 0;
  void Break() { pen = false; }
  void To(double fx, double fy) {
    const long nx = std::lround(fx), ny = std::lround(fy);
    if (!pen) {
      d += fmt::format("M{},{}", nx, ny);
      pen = true;
      moved = false;
    } else if (nx != x || ny != y) {
      d += fmt::format("{}{},{}", moved ? " " : "l", nx - x, ny - y);
      moved = true;
    }
    x = nx;
    y = ny;
  }
};

// The indices of a path series to draw: every k-th point, first and last kept.
std::vector<size_t> Stride(size_t n, size_t max_points) {
  std::vector<size_t> out;
  if (n == 0) return out;
  const size_t k = n <= max_points ? 1 : (n + max_points - 1) / max_points;
  for (size_t i = 0; i < n; i += k) out.push_back(i);
  if (out.back() != n - 1) out.push_back(n - 1);
  return out;
}

}  // namespace

const char* Hex(Colour colour) {
  switch (colour) {
    case Colour::kBlue: return "#0072B2";
    case Colour::kOrange: return "#E69F00";
    case Colour::kGreen: return "#009E73";
    case Colour::kVermillion: return "#D55E00";
    case Colour::kPurple: return "#CC79A7";
    case Colour::kSky: return "#56B4E9";
    case Colour::kYellow: return "#F0E442";
    case Colour::kBlack: return "#000000";
    case Colour::kGrey: return "#999999";
  }
  return "#000000";
}

Colour Cycle(size_t n) {
  static constexpr Colour kOrder[] = {Colour::kBlue,       Colour::kOrange, Colour::kGreen,
                                      Colour::kVermillion, Colour::kPurple, Colour::kSky,
                                      Colour::kBlack,      Colour::kYellow};
  return kOrder[n % (sizeof kOrder / sizeof kOrder[0])];
}

std::vector<double> Ticks(double lo, double hi, int count) {
  std::vector<double> out;
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo) || count < 1) return out;
  const double raw = (hi - lo) / count;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * power;
    if (step >= raw) break;
  }
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (int i = 0; i < 1000; ++i) {
    const double v = first + i * step;
    if (v > hi + step * 1e-9) break;
    out.push_back(v);
  }
  return out;
}

std::vector<size_t> Thin(const std::vector<double>& y, size_t max_points) {
  const size_t n = y.size();
  std::vector<size_t> out;
  if (n <= max_points || max_points < 4) {
    for (size_t i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  const size_t runs = max_points / 2 - 1;
  out.push_back(0);
  for (size_t r = 0; r < runs; ++r) {
    const size_t begin = 1 + r * (n - 2) / runs, end = 1 + (r + 1) * (n - 2) / runs;
    size_t lo = begin, hi = begin, gap = n;
    for (size_t i = begin; i < end; ++i) {
      if (!std::isfinite(y[i])) {
        if (gap == n) gap = i;  // keep a break in the line
        continue;
      }
      if (!std::isfinite(y[lo]) || y[i] < y[lo]) lo = i;
      if (!std::isfinite(y[hi]) || y[i] > y[hi]) hi = i;
    }
    for (size_t i : {lo, hi, gap}) {
      if (i < end) out.push_back(i);
    }
  }
  out.push_back(n - 1);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::string RenderPlot(const Plot& plot) {
  Range xr, yr;
  for (const Series& s : plot.series) {
    for (double v : s.x) xr.Add(v);
    for (double v : s.y) yr.Add(v);
    if (s.style == Style::kHistogram) yr.Add(0.0);
  }
  for (const Band& b : plot.bands) {
    yr.Add(b.lo);
    yr.Add(b.hi);
  }
  for (const RefLine& l : plot.lines) (l.vertical ? xr : yr).Add(l.at);
  for (const Mark& m : plot.marks) {
    xr.Add(m.x);
    yr.Add(m.y);
  }
  const bool empty = xr.empty() || yr.empty();
  bool bars_only = !plot.series.empty();
  for (const Series& s : plot.series) bars_only = bars_only && s.style == Style::kHistogram;
  Finish(&xr, plot.x, plot.equal_aspect ? 0.05 : (bars_only ? 0.0 : 0.0));
  Finish(&yr, plot.y, 0.05);
  double left = LeftFor(yr.lo, yr.hi, plot.y.percent);
  if (plot.equal_aspect) {
    // the same data units per pixel on both axes, centred
    const double w = kWidth - left - kRight, h = kHeight - kTop - kBottom;
    const double units = std::max((xr.hi - xr.lo) / w, (yr.hi - yr.lo) / h);
    const double xc = (xr.lo + xr.hi) / 2, yc = (yr.lo + yr.hi) / 2;
    xr = {xc - units * w / 2, xc + units * w / 2};
    yr = {yc - units * h / 2, yc + units * h / 2};
  }
  const Frame f{xr.lo, xr.hi, yr.lo, yr.hi, left};
  std::string out = Open(plot.id, plot.title);
  std::string legend;
  // bands under everything
  for (const Band& b : plot.bands) {
    const double top = f.Y(std::isfinite(b.hi) ? b.hi : yr.hi);
    const double bottom = f.Y(std::isfinite(b.lo) ? b.lo : yr.lo);
    out += fmt::format("<rect class=\"band\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/>",
                       Coord(f.left), Coord(top), Coord(kWidth - f.left - kRight),
                       Coord(std::max(0.0, bottom - top)));
    if (!b.label.empty()) legend += LegendEntry(BandSwatch(), b.label);
  }
  out += Axes(f, plot.x, plot.y, true);
  if (empty) out += NoData();
  for (const Series& s : plot.series) {
    const std::string c = Hex(s.colour);
    if (s.style == Style::kHistogram) {
      for (size_t i = 0; i < s.y.size() && i + 1 < s.x.size(); ++i) {
        if (!std::isfinite(s.y[i]) || s.y[i] <= 0) continue;
        const double x0 = f.X(s.x[i]), x1 = f.X(s.x[i + 1]);
        const double y0 = f.Y(s.y[i]), y1 = f.Y(0.0);
        out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
                           Coord(x0 + 0.5), Coord(y0), Coord(std::max(0.5, x1 - x0 - 1.0)),
                           Coord(y1 - y0), c);
      }
    } else {
      const size_t n = std::min(s.x.size(), s.y.size());
      const std::vector<size_t> keep =
          plot.equal_aspect ? Stride(n, kMaxPoints)
                            : Thin(std::vector<double>(s.y.begin(), s.y.begin() + n));
      PathWriter line;
      std::string dots;
      double last_y = 0.0;
      bool pen = false;
      for (size_t i : keep) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
          line.Break();
          pen = false;
          continue;
        }
        const double px = f.X(s.x[i]), py = f.Y(s.y[i]);
        if (s.style == Style::kStep && pen) line.To(px, f.Y(last_y));
        line.To(px, py);
        pen = true;
        last_y = s.y[i];
        dots += fmt::format("M{},{}h0", std::lround(px), std::lround(py));
      }
      const bool draws_line = s.style != Style::kPoints;
      const bool draws_dots = s.style == Style::kPoints || s.style == Style::kLinePoints;
      if (draws_line && !line.d.empty()) {
        out += fmt::format("<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"{}{}/>",
                           line.d, c, s.style == Style::kFaint ? 1 : 1.8, DashOf(s.style),
                           s.style == Style::kFaint ? " stroke-opacity=\"0.45\"" : "");
      }
      if (draws_dots && !dots.empty()) {
        out += fmt::format(
            "<path d=\"{}\" stroke=\"{}\" stroke-width=\"6\" stroke-linecap=\"round\"/>", dots, c);
      }
    }
    if (!s.label.empty()) legend += LegendEntry(Swatch(s.colour, s.style), s.label);
  }
  for (const RefLine& l : plot.lines) {
    const std::string c = Hex(l.colour);
    const std::string dash = l.dashed ? " stroke-dasharray=\"4 3\"" : "";
    if (l.vertical) {
      const double px = f.X(l.at);
      out += fmt::format("<path d=\"M{},{}V{}\" stroke=\"{}\" stroke-width=\"1.4\"{}/>", Coord(px),
                         Coord(kTop), Coord(kHeight - kBottom), c, dash);
      if (!l.label.empty()) {
        out += fmt::format("<text class=\"rl\" x=\"{}\" y=\"{}\" text-anchor=\"{}\">{}</text>",
                           Coord(px + (px > kWidth * 0.7 ? -3 : 3)), Coord(kTop + 11),
                           px > kWidth * 0.7 ? "end" : "start", Escape(l.label));
      }
    } else {
      const double py = f.Y(l.at);
      out += fmt::format("<path d=\"M{},{}H{}\" stroke=\"{}\" stroke-width=\"1.4\"{}/>",
                         Coord(f.left), Coord(py), Coord(kWidth - kRight), c, dash);
      if (!l.label.empty()) {
        out += fmt::format("<text class=\"rl\" x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
                           Coord(kWidth - kRight - 3), Coord(py - 3), Escape(l.label));
      }
    }
  }
  for (const Mark& m : plot.marks) {
    const double px = f.X(m.x), py = f.Y(m.y);
    const std::string c = Hex(m.colour);
    switch (m.shape) {
      case Mark::Shape::kCross:
        out += fmt::format(
            "<path d=\"M{},{}l8,8m0,-8l-8,8\" stroke=\"{}\" stroke-width=\"2\" fill=\"none\"/>",
            Coord(px - 4), Coord(py - 4), c);
        break;
      case Mark::Shape::kCircle:
        out += fmt::format(
            "<circle cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"#fff\" stroke=\"{}\" stroke-width=\"2\"/>",
            Coord(px), Coord(py), c);
        break;
      case Mark::Shape::kStar:
        out += fmt::format(
            "<path d=\"M{},{}l6,6l-6,6l-6,-6z\" fill=\"{}\" stroke=\"#000\" stroke-width=\"1\"/>",
            Coord(px), Coord(py - 6), c);
        break;
    }
    if (!m.label.empty()) {
      out += fmt::format("<text class=\"rl\" x=\"{}\" y=\"{}\">{}</text>", Coord(px + 8),
                         Coord(py - 6), Escape(m.label));
    }
  }
  for (const auto& [label, colour] : plot.legend_extra) {
    legend += LegendEntry(Swatch(colour, Style::kPoints), label);
  }
  return out + Close(legend, plot.note);
}

std::string RenderBars(const BarChart& chart) {
  const size_t n = chart.categories.size();
  Range yr;
  yr.Add(0.0);
  for (size_t i = 0; i < n; ++i) {
    double total = 0.0;
    for (const BarChart::Stack& s : chart.stacks) {
      if (i < s.values.size() && std::isfinite(s.values[i])) total += std::max(0.0, s.values[i]);
    }
    yr.Add(total);
  }
  for (const RefLine& l : chart.lines) yr.Add(l.at);
  Axis y_axis{chart.y_label, std::nullopt, std::nullopt, chart.percent};
  if (chart.percent) {
    yr = {0.0, 1.0};
  } else if (yr.hi <= 0.0) {
    yr.hi = 1.0;
  }
  // room above the bars for their notes
  const double top = yr.hi * 1.12;
  const Frame f{0.0, static_cast<double>(std::max<size_t>(n, 1)), 0.0, top,
                LeftFor(0.0, top, chart.percent)};
  std::string out = Open(chart.id, chart.title);
  out += Axes(f, Axis{chart.x_label, std::nullopt, std::nullopt, false}, y_axis, false);
  if (n == 0) out += NoData();
  const double slot = (kWidth - f.left - kRight) / std::max<size_t>(n, 1);
  const double bar = std::min(48.0, slot * 0.72);
  const size_t label_every = n <= 20 ? 1 : (n + 19) / 20;
  for (size_t i = 0; i < n; ++i) {
    const double cx = f.X(i + 0.5);
    double base = 0.0;
    for (const BarChart::Stack& s : chart.stacks) {
      if (i >= s.values.size() || !std::isfinite(s.values[i]) || s.values[i] <= 0) continue;
      const double y0 = f.Y(base + s.values[i]), y1 = f.Y(base);
      const Colour colour =
          chart.stacks.size() == 1 && i < chart.colours.size() ? chart.colours[i] : s.colour;
      out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
                         Coord(cx - bar / 2), Coord(y0), Coord(bar), Coord(std::max(0.0, y1 - y0)),
                         Hex(colour));
      base += s.values[i];
    }
    if (i < chart.highlight.size() && chart.highlight[i]) {
      const double y0 = f.Y(base), y1 = f.Y(0.0);
      out += fmt::format(
          "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#000\" "
          "stroke-width=\"2.5\"/>",
          Coord(cx - bar / 2 - 1.5), Coord(y0 - 1.5), Coord(bar + 3),
          Coord(std::max(0.0, y1 - y0) + 1.5));
    }
    if (i < chart.notes.size() && !chart.notes[i].empty()) {
      out += fmt::format("<text class=\"bn\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                         Coord(cx), Coord(f.Y(base) - 4), Escape(chart.notes[i]));
    }
    if (i % label_every == 0) {
      std::string label = chart.categories[i];
      if (label.size() > 14) label = label.substr(0, 13) + "…";
      out += fmt::format("<text class=\"tk\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                         Coord(cx), Coord(kHeight - kBottom + 15), Escape(label));
    }
  }
  for (const RefLine& l : chart.lines) {
    const double py = f.Y(l.at);
    out += fmt::format(
        "<path d=\"M{},{}H{}\" stroke=\"{}\" stroke-width=\"1.4\" stroke-dasharray=\"4 3\"/>",
        Coord(f.left), Coord(py), Coord(kWidth - kRight), Hex(l.colour));
    if (!l.label.empty()) {
      out += fmt::format("<text class=\"rl\" x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
                         Coord(kWidth - kRight - 3), Coord(py - 3), Escape(l.label));
    }
  }
  std::string legend;
  if (chart.stacks.size() > 1) {
    for (const BarChart::Stack& s : chart.stacks) {
      legend += LegendEntry(Swatch(s.colour, Style::kHistogram), s.label);
    }
  }
  for (const auto& [label, colour] : chart.legend_extra) {
    legend += LegendEntry(Swatch(colour, Style::kHistogram), label);
  }
  return out + Close(legend, chart.note);
}

}  // namespace rewardc::report
