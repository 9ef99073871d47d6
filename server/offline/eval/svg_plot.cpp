#include "server/offline/eval/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace gpa::eval {
namespace {

constexpr double kWidth = 640, kHeight = 400, kLeft = 70, kRight = 20, kTop = 40, kBottom = 60;
const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"};

std::string escaped(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string fmt(const char* format, double a, double b = 0, double c = 0, double d = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, format, a, b, c, d);
  return buf;
}

// A value axis from lo to hi (widened to nice steps), mapped onto [kTop, kHeight - kBottom].
struct Axis {
  double lo = 0, hi = 1, step = 0.2;
  Axis(double min, double max) {
    if (!(max > min)) {
      min -= 0.5;
      max += 0.5;
    }
    const double raw = (max - min) / 5.0;
    const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
    step = magnitude;
    for (const double m : {1.0, 2.0, 5.0, 10.0}) {
      step = m * magnitude;
      if (step >= raw) break;
    }
    lo = std::floor(min / step) * step;
    hi = std::ceil(max / step) * step;
  }
  double y(double v) const {
    return kHeight - kBottom - (v - lo) / (hi - lo) * (kHeight - kTop - kBottom);
  }
  double x(double v) const { return kLeft + (v - lo) / (hi - lo) * (kWidth - kLeft - kRight); }
};

std::string header(const std::string& title) {
  return fmt("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
             "viewBox=\"0 0 %.0f %.0f\" font-family=\"sans-serif\" font-size=\"12\">\n",
             kWidth, kHeight, kWidth, kHeight) +
         "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n" +
         fmt("<text x=\"%.0f\" y=\"24\" font-size=\"15\" text-anchor=\"middle\">", kWidth / 2) +
         escaped(title) + "</text>\n";
}

// The axis' tick values lo, lo + step, .., hi, each computed from lo (no drift from adding the
// step up) and a zero printed as 0, not as a rounding error's 5.55e-17.
std::vector<double> ticks(const Axis& a) {
  std::vector<double> out;
  const int n = static_cast<int>(std::lround((a.hi - a.lo) / a.step));
  for (int k = 0; k <= n; ++k) {
    const double v = a.lo + k * a.step;
    out.push_back(std::abs(v) < 1e-9 * a.step ? 0.0 : v);
  }
  return out;
}

std::string valueAxis(const Axis& a, const std::string& unit) {
  std::string s;
  for (const double v : ticks(a)) {
    s += fmt("<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n", kLeft,
             kWidth - kRight, a.y(v), a.y(v));
    s += fmt("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n", kLeft - 6, a.y(v) + 4,
             v);
  }
  s += fmt("<text x=\"16\" y=\"%.1f\" transform=\"rotate(-90 16 %.1f)\" text-anchor=\"middle\">",
           (kTop + kHeight - kBottom) / 2, (kTop + kHeight - kBottom) / 2) +
       escaped(unit) + "</text>\n";
  return s;
}

double quantile(std::vector<double> v, double q) {  // linear between order statistics
  std::sort(v.begin(), v.end());
  const double at = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(at));
  const std::size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (at - static_cast<double>(i)) * (v[j] - v[i]);
}

}  // namespace

std::string boxPlotSvg(const std::string& title, const std::string& unit,
                       const std::vector<ArmSeries>& arms, std::optional<double> paper) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  auto take = [&](double v) {
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  };
  for (const ArmSeries& a : arms) {
    for (const double v : a.values) take(v);
    for (const auto& v : {a.mean, a.low, a.high})
      if (v) take(*v);
  }
  if (paper) take(*paper);
  if (!std::isfinite(lo)) lo = 0, hi = 1;
  const Axis axis(std::min(lo, 0.0), hi);
  std::string s = header(title) + valueAxis(axis, unit);
  const double slot = (kWidth - kLeft - kRight) / std::max<std::size_t>(1, arms.size());
  for (std::size_t k = 0; k < arms.size(); ++k) {
    const ArmSeries& a = arms[k];
    const char* colour = kPalette[k % 5];
    const double cx = kLeft + slot * (static_cast<double>(k) + 0.5);
    std::vector<double> values;
    for (const double v : a.values)
      if (std::isfinite(v)) values.push_back(v);
    if (!values.empty()) {  // the box: quartiles, the median, whiskers to the extremes
      const double q1 = quantile(values, 0.25), q2 = quantile(values, 0.5),
                   q3 = quantile(values, 0.75);
      const double bx = cx - 0.22 * slot, bw = 0.24 * slot;
      s += fmt("<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#555\"/>\n",
               bx + bw / 2, bx + bw / 2, axis.y(*std::max_element(values.begin(), values.end())),
               axis.y(*std::min_element(values.begin(), values.end())));
      s += fmt("<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" ", bx, axis.y(q3), bw,
               std::max(1.0, axis.y(q1) - axis.y(q3))) +
           "fill=\"" + colour + "\" fill-opacity=\"0.3\" stroke=\"" + colour + "\"/>\n";
      s += fmt("<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke-width=\"2\" ", bx,
               bx + bw, axis.y(q2), axis.y(q2)) +
           "stroke=\"" + colour + "\"/>\n";
      for (const double v : values)
        s += fmt("<circle cx=\"%.1f\" cy=\"%.1f\" r=\"2.5\" fill-opacity=\"0.6\" ", bx + bw / 2,
                 axis.y(v)) +
             "fill=\"" + colour + "\"/>\n";
    }
    if (a.mean && std::isfinite(*a.mean)) {  // the mean and its interval, beside the box
      const double mx = values.empty() ? cx : cx + 0.12 * slot;
      const double top = a.high && std::isfinite(*a.high) ? *a.high : axis.hi;
      const double bottom = a.low && std::isfinite(*a.low) ? *a.low : *a.mean;
      s += fmt("<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke-width=\"2\" ", mx, mx,
               axis.y(top), axis.y(bottom)) +
           "stroke=\"" + colour + "\"/>\n";
      s += fmt("<rect x=\"%.1f\" y=\"%.1f\" width=\"8\" height=\"8\" ", mx - 4,
               axis.y(*a.mean) - 4) +
           "fill=\"" + colour + "\"/>\n";
      s += fmt("<text x=\"%.1f\" y=\"%.1f\">%.3g</text>\n", mx + 8, axis.y(*a.mean) + 4, *a.mean);
    }
    s += fmt("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">", cx, kHeight - kBottom + 20) +
         escaped(a.label) + "</text>\n";
  }
  if (paper) {
    s +=
        fmt("<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#000\" "
            "stroke-dasharray=\"6 4\"/>\n",
            kLeft, kWidth - kRight, axis.y(*paper), axis.y(*paper));
    s += fmt("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">paper: %g</text>\n", kWidth - kRight,
             axis.y(*paper) - 4, *paper);
  }
  s += fmt("<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\" fill=\"#555\">", kWidth / 2,
           kHeight - 16) +
       "boxes: quartiles and extremes of the trials; squares: the mean with its 95 % interval" +
       "</text>\n</svg>\n";
  return s;
}

std::string linePlotSvg(const std::string& title, const std::string& x_unit,
                        const std::string& y_unit, const std::vector<Line>& lines,
                        std::optional<double> reference) {
  double x_hi = 0, y_hi = reference.value_or(0.0);
  for (const Line& l : lines) {
    for (const double v : l.x)
      if (std::isfinite(v)) x_hi = std::max(x_hi, v);
    for (const double v : l.y)
      if (std::isfinite(v)) y_hi = std::max(y_hi, v);
  }
  const Axis ya(0.0, y_hi > 0 ? y_hi : 1.0), xa(0.0, x_hi > 0 ? x_hi : 1.0);
  std::string s = header(title) + valueAxis(ya, y_unit);
  for (const double v : ticks(xa))
    s += fmt("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%g</text>\n", xa.x(v),
             kHeight - kBottom + 16, v);
  s += fmt("<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">", kWidth / 2,
           kHeight - kBottom + 34) +
       escaped(x_unit) + "</text>\n";
  std::vector<int> legend;
  for (const Line& l : lines) {
    std::string points;
    for (std::size_t i = 0; i < l.x.size() && i < l.y.size(); ++i) {
      if (!std::isfinite(l.x[i]) || !std::isfinite(l.y[i])) continue;
      points += fmt("%.1f,%.1f ", xa.x(l.x[i]), ya.y(l.y[i]));
    }
    s += std::string("<polyline fill=\"none\" stroke-opacity=\"0.7\" stroke=\"") +
         kPalette[l.colour % 5] + "\" points=\"" + points + "\"/>\n";
    if (std::find(legend.begin(), legend.end(), l.colour) == legend.end()) {
      const double y = kTop + 14.0 * static_cast<double>(legend.size());
      s +=
          fmt("<rect x=\"%.1f\" y=\"%.1f\" width=\"10\" height=\"10\" ", kWidth - kRight - 150, y) +
          "fill=\"" + kPalette[l.colour % 5] + "\"/>\n" +
          fmt("<text x=\"%.1f\" y=\"%.1f\">", kWidth - kRight - 136, y + 9) + escaped(l.label) +
          "</text>\n";
      legend.push_back(l.colour);
    }
  }
  if (reference) {
    s +=
        fmt("<line x1=\"%.1f\" x2=\"%.1f\" y1=\"%.1f\" y2=\"%.1f\" stroke=\"#000\" "
            "stroke-dasharray=\"6 4\"/>\n",
            kLeft, kWidth - kRight, ya.y(*reference), ya.y(*reference));
  }
  return s + "</svg>\n";
}

}  // namespace gpa::eval
