// A small log–log line-plot rasterizer for the benchmark programs: axes, decade ticks with
// labels (1e-3, 1e0, ...), minor ticks at 2..9 × 10^k, light decade grid lines, one colour
// and marker per curve, a legend to the right of the plot area, a title and axis labels.
// Text uses a built-in 5×7 bitmap font (ASCII 32..126; g j p q y descend two rows further),
// drawn at an integer scale.
//
//   vbd::bench::LogLogPlot p;
//   p.title = "beam";  p.x_label = "time per step [ms]";  p.y_label = "relative error";
//   p.series.push_back({"vbd", {0.1, 0.2, 0.4}, {1e-1, 1e-2, 1e-3}});
//   const std::vector<std::uint8_t> rgb = vbd::bench::render(p);  // p.width × p.height × 3
//
// Points with a non-positive or non-finite coordinate are left out (a log axis cannot show
// them); a curve is broken there. The axis ranges are the data's, widened to whole decades.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace vbd::bench {

struct Series {
  std::string label;
  std::vector<double> x, y;
};

struct LogLogPlot {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  int width = 1100, height = 700;
  // Fixed ranges (both > 0) instead of the data's; 0 = from the data.
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
};

namespace plot_detail {

using RGB = std::array<std::uint8_t, 3>;

// 5×7 glyphs for ASCII 32..126: 7 rows, top first, bit 4 = leftmost column.
inline constexpr std::uint8_t FONT[95][7] = {
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00},  // ' '
    {0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04},  // !
    {0x0A, 0x0A, 0x00, 0x00, 0x00, 0x00, 0x00},  // "
    {0x0A, 0x0A, 0x1F, 0x0A, 0x1F, 0x0A, 0x0A},  // #
    {0x04, 0x0F, 0x14, 0x0E, 0x05, 0x1E, 0x04},  // $
    {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03},  // %
    {0x0C, 0x12, 0x14, 0x08, 0x15, 0x12, 0x0D},  // &
    {0x04, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00},  // '
    {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02},  // (
    {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08},  // )
    {0x00, 0x04, 0x15, 0x0E, 0x15, 0x04, 0x00},  // *
    {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00},  // +
    {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08},  // ,
    {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00},  // -
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C},  // .
    {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00},  // /
    {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E},  // 0
    {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},  // 1
    {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F},  // 2
    {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},  // 3
    {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02},  // 4
    {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},  // 5
    {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E},  // 6
    {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},  // 7
    {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E},  // 8
    {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C},  // 9
    {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00},  // :
    {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x04, 0x08},  // ;
    {0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02},  // <
    {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00},  // =
    {0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08},  // >
    {0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04},  // ?
    {0x0E, 0x11, 0x01, 0x0D, 0x15, 0x15, 0x0E},  // @
    {0x0E, 0x11, 0x11, 0x11, 0x1F, 0x11, 0x11},  // A
    {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E},  // B
    {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E},  // C
    {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C},  // D
    {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F},  // E
    {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10},  // F
    {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F},  // G
    {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11},  // H
    {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E},  // I
    {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C},  // J
    {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11},  // K
    {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F},  // L
    {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11},  // M
    {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11},  // N
    {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E},  // O
    {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10},  // P
    {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D},  // Q
    {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11},  // R
    {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E},  // S
    {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},  // T
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E},  // U
    {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04},  // V
    {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A},  // W
    {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11},  // X
    {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04},  // Y
    {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F},  // Z
    {0x0E, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0E},  // [
    {0x00, 0x10, 0x08, 0x04, 0x02, 0x01, 0x00},  // backslash
    {0x0E, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0E},  // ]
    {0x04, 0x0A, 0x11, 0x00, 0x00, 0x00, 0x00},  // ^
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F},  // _
    {0x08, 0x04, 0x02, 0x00, 0x00, 0x00, 0x00},  // `
    {0x00, 0x00, 0x0E, 0x01, 0x0F, 0x11, 0x0F},  // a
    {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1E},  // b
    {0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E},  // c
    {0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F},  // d
    {0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E},  // e
    {0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08},  // f
    {0x00, 0x0F, 0x11, 0x11, 0x0F, 0x01, 0x0E},  // g
    {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11},  // h
    {0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E},  // i
    {0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0C},  // j
    {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12},  // k
    {0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E},  // l
    {0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11},  // m
    {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11},  // n
    {0x00, 0x00, 0x0E, 0x11, 0x11, 0x11, 0x0E},  // o
    {0x00, 0x00, 0x1E, 0x11, 0x1E, 0x10, 0x10},  // p
    {0x00, 0x00, 0x0D, 0x13, 0x0F, 0x01, 0x01},  // q
    {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10},  // r
    {0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E},  // s
    {0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06},  // t
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0D},  // u
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x0A, 0x04},  // v
    {0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0A},  // w
    {0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11},  // x
    {0x00, 0x00, 0x11, 0x11, 0x0F, 0x01, 0x0E},  // y
    {0x00, 0x00, 0x1F, 0x02, 0x04, 0x08, 0x1F},  // z
    {0x02, 0x04, 0x04, 0x08, 0x04, 0x04, 0x02},  // {
    {0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},  // |
    {0x08, 0x04, 0x04, 0x02, 0x04, 0x04, 0x08},  // }
    {0x00, 0x00, 0x08, 0x15, 0x02, 0x00, 0x00},  // ~
};
// g j p q y with descenders: 9 rows (the 7 above plus two below the baseline).
inline constexpr char DESCENDERS[] = "gjpqy";
inline constexpr std::uint8_t FONT_DESC[5][9] = {
    {0x00, 0x00, 0x0F, 0x11, 0x11, 0x11, 0x0F, 0x01, 0x0E},  // g
    {0x02, 0x00, 0x06, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C},  // j
    {0x00, 0x00, 0x1E, 0x11, 0x11, 0x11, 0x1E, 0x10, 0x10},  // p
    {0x00, 0x00, 0x0F, 0x11, 0x11, 0x11, 0x0F, 0x01, 0x01},  // q
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x11, 0x0F, 0x01, 0x0E},  // y
};
inline constexpr int GLYPH_W = 6, GLYPH_H = 10;  // cell incl. spacing and descenders

// Distinct colours (Okabe–Ito-like first, then darker variants).
inline constexpr RGB PALETTE[] = {
    {0, 114, 178},  {213, 94, 0},   {0, 158, 115},  {204, 121, 167}, {230, 159, 0},
    {86, 180, 233}, {0, 0, 0},      {160, 40, 40},  {100, 100, 220}, {120, 120, 0},
    {0, 90, 90},    {150, 0, 150},  {90, 60, 20},   {255, 60, 120},  {60, 170, 60},
};
inline constexpr int PALETTE_SIZE = int(sizeof(PALETTE) / sizeof(PALETTE[0]));

class Canvas {
 public:
  Canvas(int w, int h) : m_w(w), m_h(h), m_px(std::size_t(w) * std::size_t(h) * 3, 255) {}
  int width() const { return m_w; }
  int height() const { return m_h; }
  std::vector<std::uint8_t>& pixels() { return m_px; }

  void set(int x, int y, const RGB& c) {
    if (x < 0 || y < 0 || x >= m_w || y >= m_h) return;
    std::uint8_t* p = &m_px[(std::size_t(y) * std::size_t(m_w) + std::size_t(x)) * 3];
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
  }
  void fill_rect(int x0, int y0, int x1, int y1, const RGB& c) {
    for (int y = std::max(0, y0); y <= std::min(m_h - 1, y1); ++y)
      for (int x = std::max(0, x0); x <= std::min(m_w - 1, x1); ++x) set(x, y, c);
  }
  // Bresenham line with a square pen of side `pen`, clipped to [cx0, cx1] × [cy0, cy1].
  void line(int x0, int y0, int x1, int y1, const RGB& c, int pen = 1, int cx0 = 0, int cy0 = 0,
            int cx1 = std::numeric_limits<int>::max(), int cy1 = std::numeric_limits<int>::max()) {
    const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
    const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    int err = dx + dy;
    const int lo = -(pen - 1) / 2, hi = pen / 2;
    for (;;) {
      if (x0 >= cx0 && x0 <= cx1 && y0 >= cy0 && y0 <= cy1)
        for (int a = lo; a <= hi; ++a)
          for (int b = lo; b <= hi; ++b) set(x0 + a, y0 + b, c);
      if (x0 == x1 && y0 == y1) break;
      const int e2 = 2 * err;
      if (e2 >= dy) {
        err += dy;
        x0 += sx;
      }
      if (e2 <= dx) {
        err += dx;
        y0 += sy;
      }
    }
  }
  // Text with its top-left corner at (x, y); vertical = rotated 90° anticlockwise (reads
  // bottom to top), (x, y) then the bottom-left corner of the first glyph.
  void text(int x, int y, const std::string& s, const RGB& c, int scale = 1,
            bool vertical = false) {
    int pos = 0;
    for (const char ch : s) {
      const int code = static_cast<unsigned char>(ch);
      const std::uint8_t* g = FONT[(code >= 32 && code <= 126 ? code : '?') - 32];
      int rows = 7;
      for (int d = 0; d < 5; ++d)
        if (ch == DESCENDERS[d]) g = FONT_DESC[d], rows = 9;
      for (int r = 0; r < rows; ++r)
        for (int col = 0; col < 5; ++col) {
          if (!(g[r] & (0x10 >> col))) continue;
          for (int a = 0; a < scale; ++a)
            for (int b = 0; b < scale; ++b) {
              const int u = (pos * GLYPH_W + col) * scale + a;  // along the text
              const int v = r * scale + b;                      // down the glyph
              if (!vertical) set(x + u, y + v, c);
              else set(x + v - GLYPH_H * scale, y - u, c);
            }
        }
      ++pos;
    }
  }
  static int text_width(const std::string& s, int scale) {
    return int(s.size()) * GLYPH_W * scale;
  }

 private:
  int m_w, m_h;
  std::vector<std::uint8_t> m_px;
};

inline bool usable(double x, double y) {
  return std::isfinite(x) && std::isfinite(y) && x > 0 && y > 0;
}

// Decade label: 1e-3, 1e0, 1e2.
inline std::string decade_label(int e) { return "1e" + std::to_string(e); }

// Marker shapes, cycled with a period coprime to the palette's.
inline void marker(Canvas& cv, int x, int y, int shape, const RGB& c) {
  const int r = 4;
  switch (shape % 4) {
    case 0:  // filled square
      cv.fill_rect(x - r + 1, y - r + 1, x + r - 1, y + r - 1, c);
      break;
    case 1:  // circle outline
      for (int a = -r; a <= r; ++a)
        for (int b = -r; b <= r; ++b) {
          const int d = a * a + b * b;
          if (d <= r * r && d >= (r - 2) * (r - 2)) cv.set(x + a, y + b, c);
        }
      break;
    case 2:  // triangle
      for (int b = -r; b <= r; ++b) {
        const int half = (b + r) / 2;
        for (int a = -half; a <= half; ++a) cv.set(x + a, y + b, c);
      }
      break;
    default:  // cross
      cv.line(x - r, y - r, x + r, y + r, c, 2);
      cv.line(x - r, y + r, x + r, y - r, c, 2);
      break;
  }
}

}  // namespace plot_detail

// Renders the plot: width × height RGB pixels, rows top first.
inline std::vector<std::uint8_t> render(const LogLogPlot& p) {
  using namespace plot_detail;
  const int S = 2;  // text scale
  Canvas cv(p.width, p.height);
  const RGB black{0, 0, 0}, grid{225, 225, 225}, minor_grid{243, 243, 243};

  // Data range in log10, widened to whole decades.
  double lx0 = std::numeric_limits<double>::infinity(), lx1 = -lx0, ly0 = lx0, ly1 = -lx0;
  for (const Series& s : p.series)
    for (std::size_t k = 0; k < std::min(s.x.size(), s.y.size()); ++k)
      if (usable(s.x[k], s.y[k])) {
        lx0 = std::min(lx0, std::log10(s.x[k]));
        lx1 = std::max(lx1, std::log10(s.x[k]));
        ly0 = std::min(ly0, std::log10(s.y[k]));
        ly1 = std::max(ly1, std::log10(s.y[k]));
      }
  if (!(lx0 <= lx1)) lx0 = 0, lx1 = 1;
  if (!(ly0 <= ly1)) ly0 = 0, ly1 = 1;
  if (p.x_min > 0 && p.x_max > p.x_min) lx0 = std::log10(p.x_min), lx1 = std::log10(p.x_max);
  if (p.y_min > 0 && p.y_max > p.y_min) ly0 = std::log10(p.y_min), ly1 = std::log10(p.y_max);
  int ex0 = int(std::floor(lx0 + 1e-9)), ex1 = int(std::ceil(lx1 - 1e-9));
  int ey0 = int(std::floor(ly0 + 1e-9)), ey1 = int(std::ceil(ly1 - 1e-9));
  if (ex1 <= ex0) ex1 = ex0 + 1;
  if (ey1 <= ey0) ey1 = ey0 + 1;

  // Layout: legend column on the right, sized to the longest label.
  std::size_t longest = 0;
  for (const Series& s : p.series) longest = std::max(longest, s.label.size());
  const int legend_w = p.series.empty() ? 0 : 50 + int(longest) * GLYPH_W * S + 20;
  const int left = 110, top = 50, bottom = p.height - 75;
  const int right = p.width - 20 - legend_w;
  const auto px = [&](double x) {
    return left + int(std::lround((std::log10(x) - ex0) / double(ex1 - ex0) * (right - left)));
  };
  const auto py = [&](double y) {
    return bottom - int(std::lround((std::log10(y) - ey0) / double(ey1 - ey0) * (bottom - top)));
  };

  // Grid and ticks.
  for (int e = ex0; e <= ex1; ++e) {
    const int x = px(std::pow(10.0, e));
    if (e < ex1 && ex1 - ex0 <= 8)
      for (int m = 2; m <= 9; ++m) {
        const int xm = px(m * std::pow(10.0, e));
        cv.line(xm, top, xm, bottom, minor_grid);
        cv.line(xm, bottom, xm, bottom - 5, black);
      }
    cv.line(x, top, x, bottom, grid);
    cv.line(x, bottom, x, bottom - 10, black);
    const std::string t = decade_label(e);
    cv.text(x - Canvas::text_width(t, S) / 2, bottom + 10, t, black, S);
  }
  for (int e = ey0; e <= ey1; ++e) {
    const int y = py(std::pow(10.0, e));
    if (e < ey1 && ey1 - ey0 <= 8)
      for (int m = 2; m <= 9; ++m) {
        const int ym = py(m * std::pow(10.0, e));
        cv.line(left, ym, right, ym, minor_grid);
        cv.line(left, ym, left + 5, ym, black);
      }
    cv.line(left, y, right, y, grid);
    cv.line(left, y, left + 10, y, black);
    const std::string t = decade_label(e);
    cv.text(left - 10 - Canvas::text_width(t, S), y - 7 * S / 2, t, black, S);
  }
  // Frame.
  cv.line(left, top, right, top, black, 2);
  cv.line(left, bottom, right, bottom, black, 2);
  cv.line(left, top, left, bottom, black, 2);
  cv.line(right, top, right, bottom, black, 2);

  // Curves: segments between consecutive usable points, then markers on top.
  for (std::size_t si = 0; si < p.series.size(); ++si) {
    const Series& s = p.series[si];
    const RGB c = PALETTE[si % PALETTE_SIZE];
    bool have = false;
    int qx = 0, qy = 0;
    for (std::size_t k = 0; k < std::min(s.x.size(), s.y.size()); ++k) {
      if (!usable(s.x[k], s.y[k])) {
        have = false;
        continue;
      }
      const int x = px(s.x[k]), y = py(s.y[k]);
      if (have) cv.line(qx, qy, x, y, c, 2, left, top, right, bottom);
      qx = x, qy = y, have = true;
    }
    for (std::size_t k = 0; k < std::min(s.x.size(), s.y.size()); ++k) {
      if (!usable(s.x[k], s.y[k])) continue;
      const int x = px(s.x[k]), y = py(s.y[k]);
      if (x >= left && x <= right && y >= top && y <= bottom) marker(cv, x, y, int(si), c);
    }
  }

  // Legend.
  if (!p.series.empty()) {
    const int lx = right + 20;
    int ly = top;
    for (std::size_t si = 0; si < p.series.size(); ++si) {
      const RGB c = PALETTE[si % PALETTE_SIZE];
      const int yc = ly + 7 * S / 2;
      cv.line(lx, yc, lx + 36, yc, c, 2);
      marker(cv, lx + 18, yc, int(si), c);
      cv.text(lx + 46, ly, p.series[si].label, black, S);
      ly += GLYPH_H * S + 6;
    }
  }

  // Title and axis labels.
  cv.text(left + ((right - left) - Canvas::text_width(p.title, S)) / 2, 15, p.title, black, S);
  cv.text(left + ((right - left) - Canvas::text_width(p.x_label, S)) / 2, bottom + 40, p.x_label,
          black, S);
  cv.text(12 + GLYPH_H * S, top + (bottom - top + Canvas::text_width(p.y_label, S)) / 2,
          p.y_label, black, S, true);
  return std::move(cv.pixels());
}

}  // namespace vbd::bench
