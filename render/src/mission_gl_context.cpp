// The per-thread OSMesa context and its framebuffer objects.
#include "mission_gl_context.h"

#include <GL/osmesa.h>

#include <stdexcept>
#include <string>

namespace ecaso::render {
namespace {

constexpr int kSamples = 4;
// Targets up to this many pixels stay allocated for the next render (2048 x 2048 at 4x MSAA is
// 64 MiB); bigger ones are freed after each render.
constexpr long long kKeepTargetPixels = 2048LL * 2048LL;
// OSMesa needs a bound colour buffer to make a context current; all drawing goes to FBOs.
constexpr int kDefaultBufferSide = 16;

}  // namespace

MissionGlContext::MissionGlContext()
    : default_buffer_(static_cast<std::size_t>(kDefaultBufferSide) * kDefaultBufferSide * 4) {
  osmesa_context_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (osmesa_context_ == nullptr) throw std::runtime_error("render: OSMesaCreateContextExt failed");
  try {
    MakeCurrent();
  } catch (...) {
    OSMesaDestroyContext(static_cast<OSMesaContext>(osmesa_context_));
    throw;
  }
}

void MissionGlContext::MakeCurrent() {
  if (!OSMesaMakeCurrent(static_cast<OSMesaContext>(osmesa_context_), default_buffer_.data(), GL_UNSIGNED_BYTE,
                         kDefaultBufferSide, kDefaultBufferSide)) {
    throw std::runtime_error("render: OSMesaMakeCurrent failed");
  }
}

MissionGlContext::~MissionGlContext() {
  ReleaseTargets();
  OSMesaDestroyContext(static_cast<OSMesaContext>(osmesa_context_));
}

void MissionGlContext::ReleaseTargets() {
  if (msaa_framebuffer_ != 0) glDeleteFramebuffers(1, &msaa_framebuffer_);
  if (msaa_colour_ != 0) glDeleteRenderbuffers(1, &msaa_colour_);
  if (resolve_framebuffer_ != 0) glDeleteFramebuffers(1, &resolve_framebuffer_);
  if (resolve_colour_ != 0) glDeleteRenderbuffers(1, &resolve_colour_);
  msaa_framebuffer_ = msaa_colour_ = resolve_framebuffer_ = resolve_colour_ = 0;
  width_ = height_ = 0;
}

void MissionGlContext::BeginFrame(int width, int height) {
  // Start from a clean error state so EndFrame reports only this frame's errors.
  for (int drained = 0; drained < 64 && glGetError() != GL_NO_ERROR; ++drained) {
  }
  if (width != width_ || height != height_ || msaa_framebuffer_ == 0) {
    ReleaseTargets();
    glGenRenderbuffers(1, &msaa_colour_);
    glBindRenderbuffer(GL_RENDERBUFFER, msaa_colour_);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_RGBA8, width, height);
    glGenFramebuffers(1, &msaa_framebuffer_);
    glBindFramebuffer(GL_FRAMEBUFFER, msaa_framebuffer_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_colour_);
    const GLenum msaa_status = glCheckFramebufferStatus(GL_FRAMEBUFFER);

    glGenRenderbuffers(1, &resolve_colour_);
    glBindRenderbuffer(GL_RENDERBUFFER, resolve_colour_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glGenFramebuffers(1, &resolve_framebuffer_);
    glBindFramebuffer(GL_FRAMEBUFFER, resolve_framebuffer_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_colour_);
    const GLenum resolve_status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (msaa_status != GL_FRAMEBUFFER_COMPLETE || resolve_status != GL_FRAMEBUFFER_COMPLETE) {
      ReleaseTargets();
      throw std::runtime_error("render: framebuffer incomplete for " + std::to_string(width) + "x" +
                               std::to_string(height));
    }
    width_ = width;
    height_ = height;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, msaa_framebuffer_);
  glViewport(0, 0, width, height);
}

void MissionGlContext::EndFrame(std::vector<std::uint8_t>& rgba_bottom_up) {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, msaa_framebuffer_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_framebuffer_);
  glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_framebuffer_);
  rgba_bottom_up.resize(static_cast<std::size_t>(width_) * height_ * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, rgba_bottom_up.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) throw std::runtime_error("render: GL error " + std::to_string(error));
}

void MissionGlContext::TrimTargets() {
  if (static_cast<long long>(width_) * height_ > kKeepTargetPixels) ReleaseTargets();
}

}  // namespace ecaso::render
