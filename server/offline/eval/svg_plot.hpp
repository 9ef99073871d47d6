// Small SVG charts for gpa-eval's experiment reports, written by hand (no plotting library is
// packaged for C++): per arm a box plot of the per-trial values (quartiles, whiskers to the
// extremes) with the mean and its confidence interval beside it; and line plots (speed profiles).
// Self-contained files (no scripts, no fonts fetched), readable in a browser and the console.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace gpa::eval {

struct ArmSeries {
  std::string label;
  std::vector<double> values;             // per trial (may be empty: only the interval is drawn)
  std::optional<double> mean, low, high;  // the mean and its interval (none: not drawn)
};

// One metric over the arms. `paper`: a reference value drawn as a dashed line (none: not drawn).
std::string boxPlotSvg(const std::string& title, const std::string& unit,
                       const std::vector<ArmSeries>& arms, std::optional<double> paper = {});

struct Line {
  std::string label;
  int colour = 0;  // index into the palette (one per arm)
  std::vector<double> x, y;
};
std::string linePlotSvg(const std::string& title, const std::string& x_unit,
                        const std::string& y_unit, const std::vector<Line>& lines,
                        std::optional<double> reference = {});

}  // namespace gpa::eval
