// GLU's tessellator on the CPU: callbacks collect its triangles, so no GL context is involved.
#include "polygon_fill.h"

#include <GL/glu.h>

#include <array>
#include <deque>
#include <memory>

namespace ecaso::render {
namespace {

struct TessState {
  // GLU keeps pointers to the vertices it is given and to those combine returns until the end
  // of the polygon; a deque never moves its elements.
  std::deque<std::array<GLdouble, 3>> vertices;
  std::vector<Vec2> triangles;
};

void OnVertex(void* vertex, void* state) {
  const auto* v = static_cast<const GLdouble*>(vertex);
  static_cast<TessState*>(state)->triangles.emplace_back(v[0], v[1]);
}

void OnCombine(GLdouble coords[3], void* /*neighbours*/[4], GLfloat /*weights*/[4], void** out, void* state) {
  auto& vertices = static_cast<TessState*>(state)->vertices;
  vertices.push_back({coords[0], coords[1], coords[2]});
  *out = vertices.back().data();
}

// Registering an edge-flag callback makes GLU emit separate triangles only (no fans or strips).
void OnEdgeFlag(GLboolean /*flag*/, void* /*state*/) {}

void OnBegin(GLenum /*type*/, void* /*state*/) {}
void OnEnd(void* /*state*/) {}

struct TessDeleter {
  void operator()(GLUtesselator* tess) const { gluDeleteTess(tess); }
};

}  // namespace

std::vector<Vec2> TessellateEvenOdd(const std::vector<std::vector<Vec2>>& rings) {
  TessState state;
  std::size_t finite = 0;
  for (const std::vector<Vec2>& ring : rings) {
    for (const Vec2& point : ring) finite += point.allFinite() ? 1 : 0;
  }
  if (finite < 3) return {};
  const std::unique_ptr<GLUtesselator, TessDeleter> tess(gluNewTess());
  if (!tess) return {};
  using Callback = void (*)();
  gluTessCallback(tess.get(), GLU_TESS_BEGIN_DATA, reinterpret_cast<Callback>(&OnBegin));
  gluTessCallback(tess.get(), GLU_TESS_VERTEX_DATA, reinterpret_cast<Callback>(&OnVertex));
  gluTessCallback(tess.get(), GLU_TESS_END_DATA, reinterpret_cast<Callback>(&OnEnd));
  gluTessCallback(tess.get(), GLU_TESS_COMBINE_DATA, reinterpret_cast<Callback>(&OnCombine));
  gluTessCallback(tess.get(), GLU_TESS_EDGE_FLAG_DATA, reinterpret_cast<Callback>(&OnEdgeFlag));
  gluTessProperty(tess.get(), GLU_TESS_WINDING_RULE, GLU_TESS_WINDING_ODD);
  gluTessNormal(tess.get(), 0.0, 0.0, 1.0);
  gluTessBeginPolygon(tess.get(), &state);
  for (const std::vector<Vec2>& ring : rings) {
    gluTessBeginContour(tess.get());
    for (const Vec2& point : ring) {
      if (!point.allFinite()) continue;
      state.vertices.push_back({point.x(), point.y(), 0.0});
      gluTessVertex(tess.get(), state.vertices.back().data(), state.vertices.back().data());
    }
    gluTessEndContour(tess.get());
  }
  gluTessEndPolygon(tess.get());
  // A malformed input can end a triangle early; keep whole triangles only.
  state.triangles.resize(state.triangles.size() - state.triangles.size() % 3);
  return std::move(state.triangles);
}

}  // namespace ecaso::render
