// 2-D drawing in pixel coordinates (x right, y down), tessellated into triangles on the CPU and
// drawn in submission order. Every shape is antialiased by the multisampled target.
#pragma once

#include "mission_text.h"

#include "ecaso/scenario.h"

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace ecaso::render {

struct Rgba {
  std::uint8_t r = 0, g = 0, b = 0, a = 255;
};

inline Rgba WithAlpha(Rgba colour, double alpha) {
  colour.a = static_cast<std::uint8_t>(alpha * 255.0 + 0.5);
  return colour;
}

enum class TextAlign { kLeft, kCentre, kRight };

/// Not thread-safe; draws with the GL context that is current when Flush runs.
class Canvas {
 public:
  Canvas(FontAtlas& fonts, int width, int height);
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  /// Fills the whole target with an opaque colour and drops everything submitted before it;
  /// a clear is far cheaper than a full-screen blended rectangle.
  void Clear(Rgba colour);
  void Triangle(const Vec2& a, const Vec2& b, const Vec2& c, Rgba colour);
  void Rect(double left, double top, double right, double bottom, Rgba colour);
  void RectOutline(double left, double top, double right, double bottom, double width, Rgba colour);
  /// A straight stroke with flat ends.
  void Segment(const Vec2& from, const Vec2& to, double width, Rgba colour);
  /// A stroke through the points with round joins; meant for opaque colours (joins overlap).
  void Polyline(const std::vector<Vec2>& points, double width, Rgba colour);
  /// Dashes of dash_length separated by gaps, measured along the whole polyline.
  void DashedPolyline(const std::vector<Vec2>& points, double width, double dash_length, double gap_length,
                      Rgba colour);
  void Disc(const Vec2& centre, double radius, Rgba colour);
  /// An annulus whose centre line has this radius.
  void Ring(const Vec2& centre, double radius, double thickness, Rgba colour);
  void DashedRing(const Vec2& centre, double radius, double thickness, double dash_length, double gap_length,
                  Rgba colour);
  /// A filled triangle pointing along direction with its tip at tip.
  void Arrowhead(const Vec2& tip, const Vec2& direction, double length, double half_width, Rgba colour);
  /// An X of two strokes, each arm_length from the centre.
  void Cross(const Vec2& centre, double arm_length, double width, Rgba colour);
  /// Fills the points inside an odd number of the rings (an outer ring and its holes).
  void FillPolygon(const std::vector<std::vector<Vec2>>& rings, Rgba colour);
  /// Shapes and text submitted from now on are cut to the whole pixels of this rectangle
  /// (left, top, right, bottom, rounded outwards); nullopt draws everywhere again.
  void SetClip(std::optional<std::array<double, 4>> rectangle);

  /// Draws UTF-8 text with its baseline at y; returns its advance width, px.
  double Text(double x, double baseline_y, std::string_view text, int pixel_size, Rgba colour,
              TextAlign align = TextAlign::kLeft, FontWeight weight = FontWeight::kRegular);
  double TextWidth(std::string_view text, int pixel_size, FontWeight weight = FontWeight::kRegular);
  double CapHeight(int pixel_size, FontWeight weight = FontWeight::kRegular);

  /// Draws everything submitted so far, in order, and empties the queues.
  void Flush();

 private:
  struct SolidVertex {
    float x, y;
    std::uint8_t r, g, b, a;
  };
  struct TextVertex {
    float x, y, u, v;
    std::uint8_t r, g, b, a;
  };
  enum class BatchKind { kSolid, kText };
  /// A GL scissor box: x, y (from the bottom), width, height, px.
  using ClipBox = std::array<int, 4>;
  struct Batch {
    BatchKind kind;
    std::size_t first;  // into solid_ or text_
    std::size_t count;
    std::optional<ClipBox> clip;
  };

  void Quad(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d, Rgba colour);
  void PushSolid(const Vec2& point, Rgba colour);
  void PushText(float x, float y, float u, float v, Rgba colour);
  void Extend(BatchKind kind, std::size_t count);
  void ApplyClear();
  static int SegmentsForRadius(double radius);

  FontAtlas& fonts_;
  int width_;
  int height_;
  std::vector<SolidVertex> solid_;
  std::vector<TextVertex> text_;
  std::vector<Batch> batches_;
  std::optional<Rgba> pending_clear_;
  std::optional<ClipBox> clip_;
};

}  // namespace ecaso::render
