// Tessellation of strokes, discs and glyph quads, and their submission to GL.
#include "mission_canvas.h"

#include "polygon_fill.h"

#include <GL/gl.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ecaso::render {
namespace {

constexpr double kPixelsPerCircleSegment = 2.5;
// Joins between nearly collinear segments are invisible; skipping them keeps long paths cheap.
constexpr double kJoinMinTurnCosine = 0.9996;

Vec2 Perpendicular(const Vec2& direction) { return {-direction.y(), direction.x()}; }

}  // namespace

Canvas::Canvas(FontAtlas& fonts, int width, int height) : fonts_(fonts), width_(width), height_(height) {
  fonts_.set_before_reset([this] { Flush(); });
}

Canvas::~Canvas() { fonts_.set_before_reset(nullptr); }

int Canvas::SegmentsForRadius(double radius) {
  const double circumference = 2.0 * std::numbers::pi * std::max(radius, 0.0);
  return std::clamp(static_cast<int>(std::ceil(circumference / kPixelsPerCircleSegment)), 8, 256);
}

void Canvas::PushSolid(const Vec2& point, Rgba colour) {
  solid_.push_back({static_cast<float>(point.x()), static_cast<float>(point.y()), colour.r, colour.g, colour.b,
                    colour.a});
}

void Canvas::PushText(float x, float y, float u, float v, Rgba colour) {
  text_.push_back({x, y, u, v, colour.r, colour.g, colour.b, colour.a});
}

void Canvas::Extend(BatchKind kind, std::size_t count) {
  if (!batches_.empty() && batches_.back().kind == kind && batches_.back().clip == clip_) {
    batches_.back().count += count;
    return;
  }
  const std::size_t size = kind == BatchKind::kSolid ? solid_.size() : text_.size();
  batches_.push_back({kind, size - count, count, clip_});
}

void Canvas::SetClip(std::optional<std::array<double, 4>> rectangle) {
  if (!rectangle) {
    clip_.reset();
    return;
  }
  const auto [left, top, right, bottom] = *rectangle;
  const int x0 = std::clamp(static_cast<int>(std::floor(left)), 0, width_);
  const int x1 = std::clamp(static_cast<int>(std::ceil(right)), x0, width_);
  const int y0 = std::clamp(static_cast<int>(std::floor(top)), 0, height_);
  const int y1 = std::clamp(static_cast<int>(std::ceil(bottom)), y0, height_);
  // GL counts rows from the bottom.
  clip_ = ClipBox{x0, height_ - y1, x1 - x0, y1 - y0};
}

void Canvas::Clear(Rgba colour) {
  solid_.clear();
  text_.clear();
  batches_.clear();
  pending_clear_ = colour;
}

void Canvas::ApplyClear() {
  if (!pending_clear_) return;
  glClearColor(pending_clear_->r / 255.0f, pending_clear_->g / 255.0f, pending_clear_->b / 255.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  pending_clear_.reset();
}

void Canvas::Triangle(const Vec2& a, const Vec2& b, const Vec2& c, Rgba colour) {
  PushSolid(a, colour);
  PushSolid(b, colour);
  PushSolid(c, colour);
  Extend(BatchKind::kSolid, 3);
}

void Canvas::Quad(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d, Rgba colour) {
  Triangle(a, b, c, colour);
  Triangle(a, c, d, colour);
}

void Canvas::Rect(double left, double top, double right, double bottom, Rgba colour) {
  Quad({left, top}, {right, top}, {right, bottom}, {left, bottom}, colour);
}

void Canvas::RectOutline(double left, double top, double right, double bottom, double width, Rgba colour) {
  const double half = width / 2.0;
  Rect(left - half, top - half, right + half, top + half, colour);
  Rect(left - half, bottom - half, right + half, bottom + half, colour);
  Rect(left - half, top + half, left + half, bottom - half, colour);
  Rect(right - half, top + half, right + half, bottom - half, colour);
}

void Canvas::Segment(const Vec2& from, const Vec2& to, double width, Rgba colour) {
  const Vec2 along = to - from;
  const double length = along.norm();
  if (!(length > 0.0)) return;
  const Vec2 offset = Perpendicular(along / length) * (width / 2.0);
  Quad(from + offset, to + offset, to - offset, from - offset, colour);
}

void Canvas::Polyline(const std::vector<Vec2>& points, double width, Rgba colour) {
  for (std::size_t i = 1; i < points.size(); ++i) Segment(points[i - 1], points[i], width, colour);
  for (std::size_t i = 1; i + 1 < points.size(); ++i) {
    const Vec2 incoming = points[i] - points[i - 1];
    const Vec2 outgoing = points[i + 1] - points[i];
    const double norms = incoming.norm() * outgoing.norm();
    if (norms > 0.0 && incoming.dot(outgoing) / norms > kJoinMinTurnCosine) continue;
    Disc(points[i], width / 2.0, colour);
  }
}

void Canvas::DashedPolyline(const std::vector<Vec2>& points, double width, double dash_length, double gap_length,
                            Rgba colour) {
  if (!(dash_length > 0.0) || gap_length < 0.0) return;
  const double period = dash_length + gap_length;
  double phase = 0.0;  // distance travelled within the current dash-gap period
  for (std::size_t i = 1; i < points.size(); ++i) {
    const Vec2 along = points[i] - points[i - 1];
    const double length = along.norm();
    if (!(length > 0.0)) continue;
    const Vec2 unit = along / length;
    double position = 0.0;
    while (position < length) {
      const bool in_dash = phase < dash_length;
      const double run = std::min(length - position, (in_dash ? dash_length : period) - phase);
      if (in_dash) Segment(points[i - 1] + unit * position, points[i - 1] + unit * (position + run), width, colour);
      position += run;
      phase += run;
      if (phase >= period) phase -= period;
    }
  }
}

void Canvas::Disc(const Vec2& centre, double radius, Rgba colour) {
  if (!(radius > 0.0)) return;
  const int segments = SegmentsForRadius(radius);
  Vec2 previous = centre + Vec2(radius, 0.0);
  for (int k = 1; k <= segments; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / segments;
    const Vec2 next = centre + radius * Vec2(std::cos(angle), std::sin(angle));
    Triangle(centre, previous, next, colour);
    previous = next;
  }
}

void Canvas::Ring(const Vec2& centre, double radius, double thickness, Rgba colour) {
  DashedRing(centre, radius, thickness, 0.0, 0.0, colour);
}

void Canvas::DashedRing(const Vec2& centre, double radius, double thickness, double dash_length, double gap_length,
                        Rgba colour) {
  const double outer = radius + thickness / 2.0;
  const double inner = std::max(0.0, radius - thickness / 2.0);
  if (!(outer > 0.0)) return;
  const int segments = SegmentsForRadius(outer);
  const double circumference = 2.0 * std::numbers::pi * radius;
  // A whole number of dash periods, so the pattern closes without a seam.
  const bool dashed = dash_length > 0.0 && gap_length > 0.0;
  const int periods =
      dashed ? std::max(4, static_cast<int>(std::lround(circumference / (dash_length + gap_length)))) : 1;
  const double dash_fraction = dashed ? dash_length / (dash_length + gap_length) : 1.0;
  const int pieces_per_dash = std::max(1, static_cast<int>(std::ceil(segments * dash_fraction / periods)));
  for (int period = 0; period < periods; ++period) {
    const double start = static_cast<double>(period) / periods;
    const double span = dash_fraction / periods;
    for (int piece = 0; piece < pieces_per_dash; ++piece) {
      const double a0 = 2.0 * std::numbers::pi * (start + span * piece / pieces_per_dash);
      const double a1 = 2.0 * std::numbers::pi * (start + span * (piece + 1) / pieces_per_dash);
      const Vec2 d0(std::cos(a0), std::sin(a0));
      const Vec2 d1(std::cos(a1), std::sin(a1));
      Quad(centre + outer * d0, centre + outer * d1, centre + inner * d1, centre + inner * d0, colour);
    }
  }
}

void Canvas::Arrowhead(const Vec2& tip, const Vec2& direction, double length, double half_width, Rgba colour) {
  const double norm = direction.norm();
  if (!(norm > 0.0)) return;
  const Vec2 unit = direction / norm;
  const Vec2 base = tip - unit * length;
  Triangle(tip, base + Perpendicular(unit) * half_width, base - Perpendicular(unit) * half_width, colour);
}

void Canvas::Cross(const Vec2& centre, double arm_length, double width, Rgba colour) {
  const double d = arm_length / std::numbers::sqrt2;
  Segment(centre + Vec2(-d, -d), centre + Vec2(d, d), width, colour);
  Segment(centre + Vec2(-d, d), centre + Vec2(d, -d), width, colour);
}

void Canvas::FillPolygon(const std::vector<std::vector<Vec2>>& rings, Rgba colour) {
  const std::vector<Vec2> triangles = TessellateEvenOdd(rings);
  for (std::size_t i = 0; i + 2 < triangles.size(); i += 3) {
    Triangle(triangles[i], triangles[i + 1], triangles[i + 2], colour);
  }
}

double Canvas::TextWidth(std::string_view text, int pixel_size, FontWeight weight) {
  return fonts_.Advance(weight, pixel_size, DecodeUtf8(text));
}

double Canvas::CapHeight(int pixel_size, FontWeight weight) { return fonts_.CapHeight(weight, pixel_size); }

double Canvas::Text(double x, double baseline_y, std::string_view text, int pixel_size, Rgba colour,
                    TextAlign align, FontWeight weight) {
  const std::u32string codepoints = DecodeUtf8(text);
  const double width = fonts_.Advance(weight, pixel_size, codepoints);
  if (align == TextAlign::kCentre) x -= width / 2.0;
  if (align == TextAlign::kRight) x -= width;
  // Whole-pixel glyph placement keeps the hinted bitmaps crisp.
  double pen = std::round(x);
  const double baseline = std::round(baseline_y);
  for (const char32_t codepoint : codepoints) {
    const AtlasGlyph& glyph = fonts_.Glyph(weight, pixel_size, codepoint);
    if (glyph.bitmap_width > 0) {
      const auto left = static_cast<float>(pen + glyph.bitmap_left);
      const auto top = static_cast<float>(baseline - glyph.bitmap_top);
      const auto right = left + static_cast<float>(glyph.bitmap_width);
      const auto bottom = top + static_cast<float>(glyph.bitmap_rows);
      PushText(left, top, glyph.u0, glyph.v0, colour);
      PushText(right, top, glyph.u1, glyph.v0, colour);
      PushText(right, bottom, glyph.u1, glyph.v1, colour);
      PushText(left, top, glyph.u0, glyph.v0, colour);
      PushText(right, bottom, glyph.u1, glyph.v1, colour);
      PushText(left, bottom, glyph.u0, glyph.v1, colour);
      Extend(BatchKind::kText, 6);
    }
    pen += glyph.advance;
  }
  return width;
}

void Canvas::Flush() {
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(0.0, width_, height_, 0.0, -1.0, 1.0);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_CULL_FACE);
  glEnable(GL_MULTISAMPLE);
  glEnable(GL_BLEND);
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  ApplyClear();
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  for (const Batch& batch : batches_) {
    if (batch.clip) {
      glEnable(GL_SCISSOR_TEST);
      glScissor((*batch.clip)[0], (*batch.clip)[1], (*batch.clip)[2], (*batch.clip)[3]);
    } else {
      glDisable(GL_SCISSOR_TEST);
    }
    if (batch.kind == BatchKind::kSolid) {
      glDisable(GL_TEXTURE_2D);
      glDisableClientState(GL_TEXTURE_COORD_ARRAY);
      glVertexPointer(2, GL_FLOAT, sizeof(SolidVertex), &solid_[batch.first].x);
      glColorPointer(4, GL_UNSIGNED_BYTE, sizeof(SolidVertex), &solid_[batch.first].r);
    } else {
      glEnable(GL_TEXTURE_2D);
      glBindTexture(GL_TEXTURE_2D, fonts_.texture());
      // Alpha texture, modulate: the vertex colour with the glyph's coverage as alpha.
      glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
      glEnableClientState(GL_TEXTURE_COORD_ARRAY);
      glVertexPointer(2, GL_FLOAT, sizeof(TextVertex), &text_[batch.first].x);
      glTexCoordPointer(2, GL_FLOAT, sizeof(TextVertex), &text_[batch.first].u);
      glColorPointer(4, GL_UNSIGNED_BYTE, sizeof(TextVertex), &text_[batch.first].r);
    }
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(batch.count));
  }
  glDisableClientState(GL_TEXTURE_COORD_ARRAY);
  glDisableClientState(GL_COLOR_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
  glDisable(GL_TEXTURE_2D);
  glDisable(GL_SCISSOR_TEST);
  solid_.clear();
  text_.clear();
  batches_.clear();
}

}  // namespace ecaso::render
