// plugins/allocation/charts.cc — SVG Gantt and workload charts (charts.h). Numbers are
// printed with fixed precision so the same run gives the same bytes.
#include "plugins/allocation/charts.h"

#include <algorithm>
#include <cstdio>
#include <string>

namespace hrc::alloc {
namespace {

std::string F(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

std::string Esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

double NiceStep(double span) {
  const double steps[] = {1, 2, 5, 10, 20, 25, 50, 100, 200, 500, 1000, 2000, 5000};
  for (double s : steps)
    if (span / s <= 12) return s;
  return 10000;
}

}  // namespace

std::string GanttSvg(const std::vector<std::string>& agents, const std::vector<GanttBar>& bars,
                     const std::string& title) {
  const double left = 90, right = 20, top = 40, lane = 46, width = 900;
  double tmax = 0;
  for (const auto& b : bars) tmax = std::max(tmax, b.end_s);
  if (tmax <= 0) tmax = 1;
  const double plot_w = width - left - right;
  const double height = top + lane * static_cast<double>(agents.size()) + 50;
  auto X = [&](double t) { return left + plot_w * t / tmax; };
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + F(width) + "\" height=\"" +
                  F(height) + "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  s += "<text x=\"" + F(left) + "\" y=\"20\" font-size=\"14\">" + Esc(title) + "</text>\n";
  const double step = NiceStep(tmax);
  const double axis_y = top + lane * static_cast<double>(agents.size());
  for (double t = 0; t <= tmax + 1e-9; t += step) {
    s += "<line x1=\"" + F(X(t)) + "\" y1=\"" + F(top) + "\" x2=\"" + F(X(t)) + "\" y2=\"" +
         F(axis_y) + "\" stroke=\"#ddd\"/>\n";
    s += "<text x=\"" + F(X(t)) + "\" y=\"" + F(axis_y + 15) + "\" text-anchor=\"middle\">" + F(t) +
         "</text>\n";
  }
  s += "<text x=\"" + F(left + plot_w / 2) + "\" y=\"" + F(axis_y + 32) +
       "\" text-anchor=\"middle\">time [s]</text>\n";
  const char* colours[] = {"#4e79a7", "#f28e2b", "#59a14f", "#e15759"};
  for (std::size_t a = 0; a < agents.size(); ++a) {
    double y = top + lane * static_cast<double>(a);
    s += "<text x=\"" + F(left - 8) + "\" y=\"" + F(y + lane / 2 + 4) + "\" text-anchor=\"end\">" +
         Esc(agents[a]) + "</text>\n";
    for (const auto& b : bars) {
      if (b.agent != agents[a]) continue;
      double x0 = X(b.start_s), x1 = X(b.end_s);
      s += "<rect x=\"" + F(x0) + "\" y=\"" + F(y + 6) + "\" width=\"" + F(std::max(0.5, x1 - x0)) +
           "\" height=\"" + F(lane - 12) + "\" fill=\"" + colours[a % 4] +
           "\" stroke=\"#222\" stroke-width=\"0.5\"><title>" + Esc(b.task) + " " + F(b.start_s) +
           "-" + F(b.end_s) + " s</title></rect>\n";
      s += "<text x=\"" + F((x0 + x1) / 2) + "\" y=\"" + F(y + lane / 2 + 4) +
           "\" text-anchor=\"middle\" fill=\"#fff\" font-size=\"9\">" + Esc(b.task) + "</text>\n";
    }
  }
  s += "</svg>\n";
  return s;
}

std::string WorkloadSvg(const std::vector<WorkloadPoint>& curve, double limit,
                        const std::string& title, bool show_excess) {
  const double left = 60, right = 20, top = 40, width = 900, plot_h = 300;
  double tmax = 1, ymax = limit * 1.5, ymin = 0;
  for (const auto& p : curve) {
    tmax = std::max(tmax, p.t_s);
    ymax = std::max({ymax, p.energy, p.eq5 + limit});
    if (show_excess) ymax = std::max(ymax, p.excess);
  }
  ymax *= 1.05;
  const double plot_w = width - left - right;
  auto X = [&](double t) { return left + plot_w * t / tmax; };
  auto Y = [&](double v) { return top + plot_h * (1 - (v - ymin) / (ymax - ymin)); };
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + F(width) + "\" height=\"" +
                  F(top + plot_h + 60) + "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  s += "<text x=\"" + F(left) + "\" y=\"20\" font-size=\"14\">" + Esc(title) + "</text>\n";
  s += "<rect x=\"" + F(left) + "\" y=\"" + F(top) + "\" width=\"" + F(plot_w) + "\" height=\"" +
       F(plot_h) + "\" fill=\"none\" stroke=\"#888\"/>\n";
  const double step = NiceStep(tmax);
  for (double t = 0; t <= tmax + 1e-9; t += step)
    s += "<text x=\"" + F(X(t)) + "\" y=\"" + F(top + plot_h + 15) + "\" text-anchor=\"middle\">" +
         F(t) + "</text>\n";
  for (int k = 0; k <= 4; ++k) {
    double v = ymin + (ymax - ymin) * k / 4;
    s += "<text x=\"" + F(left - 6) + "\" y=\"" + F(Y(v) + 4) + "\" text-anchor=\"end\">" + F(v) +
         "</text>\n";
  }
  s += "<text x=\"" + F(left + plot_w / 2) + "\" y=\"" + F(top + plot_h + 32) +
       "\" text-anchor=\"middle\">time [s]</text>\n";
  // E(t), a step function.
  std::string pe, pw, px;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    const auto& p = curve[i];
    if (i > 0) pe += " " + F(X(p.t_s)) + "," + F(Y(curve[i - 1].energy));
    pe += " " + F(X(p.t_s)) + "," + F(Y(p.energy));
    pw += " " + F(X(p.t_s)) + "," + F(Y(p.eq5 + limit));
    px += " " + F(X(p.t_s)) + "," + F(Y(p.excess));
  }
  s += "<polyline fill=\"none\" stroke=\"#bbb\" points=\"" + pe + "\"/>\n";
  s += "<polyline fill=\"none\" stroke=\"#4e79a7\" stroke-width=\"2\" points=\"" + pw + "\"/>\n";
  if (show_excess)
    s += "<polyline fill=\"none\" stroke=\"#59a14f\" stroke-dasharray=\"4 3\" points=\"" + px +
         "\"/>\n";
  s += "<line x1=\"" + F(left) + "\" y1=\"" + F(Y(limit)) + "\" x2=\"" + F(left + plot_w) +
       "\" y2=\"" + F(Y(limit)) + "\" stroke=\"#e15759\" stroke-dasharray=\"6 4\"/>\n";
  s += "<text x=\"" + F(left + plot_w - 4) + "\" y=\"" + F(Y(limit) - 4) +
       "\" text-anchor=\"end\" fill=\"#e15759\">limit E_L = " + F(limit) + "</text>\n";
  s += "<text x=\"" + F(left + 6) + "\" y=\"" + F(top + 14) +
       "\" fill=\"#4e79a7\">running mean of E = W(t) + E_L (Eq. 5)</text>\n";
  s += "<text x=\"" + F(left + 6) + "\" y=\"" + F(top + 28) +
       "\" fill=\"#999\">E(t) (Eq. 4)</text>\n";
  if (show_excess)
    s += "<text x=\"" + F(left + 6) + "\" y=\"" + F(top + 42) +
         "\" fill=\"#59a14f\">excess X(t)</text>\n";
  s += "</svg>\n";
  return s;
}

}  // namespace hrc::alloc
