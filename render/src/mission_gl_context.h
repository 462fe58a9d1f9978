// An OSMesa context with a 4x multisampled target and a single-sample resolve target that are
// kept between renders of the same size. Use one per thread: a context is current on one thread.
#pragma once

#include <GL/gl.h>
#include <GL/glext.h>

#include <cstdint>
#include <vector>

namespace ecaso::render {

class MissionGlContext {
 public:
  /// Creates the context and makes it current. Throws std::runtime_error when OSMesa cannot.
  MissionGlContext();
  MissionGlContext(const MissionGlContext&) = delete;
  MissionGlContext& operator=(const MissionGlContext&) = delete;
  ~MissionGlContext();

  /// Makes this context current on the calling thread. Throws std::runtime_error on failure.
  void MakeCurrent();

  /// Binds a multisampled draw target of this size, (re)allocating it when the size changed.
  void BeginFrame(int width, int height);
  /// Resolves the samples and reads the image: RGBA, rows bottom-up, as glReadPixels gives them.
  void EndFrame(std::vector<std::uint8_t>& rgba_bottom_up);
  /// Frees targets larger than the keep limit, so one huge image does not pin its memory.
  void TrimTargets();

 private:
  void ReleaseTargets();

  void* osmesa_context_ = nullptr;  // OSMesaContext, kept opaque to keep osmesa.h out of here
  std::vector<std::uint8_t> default_buffer_;
  int width_ = 0;
  int height_ = 0;
  GLuint msaa_framebuffer_ = 0;
  GLuint msaa_colour_ = 0;
  GLuint resolve_framebuffer_ = 0;
  GLuint resolve_colour_ = 0;
};

}  // namespace ecaso::render
