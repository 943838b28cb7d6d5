#include "simulator/render/gl_context.h"

#include <algorithm>
#include <array>
#include <stdexcept>

#include "simulator/render/gl.h"

namespace esvio::render {

struct GlContext::Impl {
  OSMesaContext ctx = nullptr;
  std::array<unsigned char, 4> dummy{};  // the 1x1 RGBA buffer OSMesa insists on
};

GlContext::GlContext() : impl_(std::make_unique<Impl>()) {
  // Ask for the newest core profile first (4.5 brings glClipControl), then the 3.3 minimum.
  for (const auto& [maj, min] : {std::pair{4, 5}, std::pair{3, 3}}) {
    const int attribs[] = {OSMESA_FORMAT,       OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,   0,
                           OSMESA_STENCIL_BITS, 0,
                           OSMESA_ACCUM_BITS,   0,
                           OSMESA_PROFILE,      OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, maj,
                           OSMESA_CONTEXT_MINOR_VERSION, min,
                           0};
    impl_->ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (impl_->ctx) break;
  }
  if (!impl_->ctx)
    throw std::runtime_error("GlContext: OSMesaCreateContextAttribs failed to create an OpenGL 3.3 core context");
  makeCurrent();
  glGetIntegerv(GL_MAJOR_VERSION, &major_);
  glGetIntegerv(GL_MINOR_VERSION, &minor_);
  if (major_ * 10 + minor_ < 33) {
    OSMesaDestroyContext(impl_->ctx);
    throw std::runtime_error("GlContext: OpenGL " + std::to_string(major_) + "." +
                             std::to_string(minor_) + " < 3.3");
  }
  const auto* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  renderer_ = r ? r : "";
  GLint n = 0;
  glGetIntegerv(GL_NUM_EXTENSIONS, &n);
  for (GLint i = 0; i < n; ++i)
    extensions_.emplace_back(reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, i)));
  std::sort(extensions_.begin(), extensions_.end());
  has_clip_control_ = major_ * 10 + minor_ >= 45 || hasExtension("GL_ARB_clip_control");
}

GlContext::~GlContext() {
  if (!impl_ || !impl_->ctx) return;
  if (OSMesaGetCurrentContext() == impl_->ctx) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  OSMesaDestroyContext(impl_->ctx);
}

void GlContext::makeCurrent() {
  if (OSMesaGetCurrentContext() == impl_->ctx) return;
  if (!OSMesaMakeCurrent(impl_->ctx, impl_->dummy.data(), GL_UNSIGNED_BYTE, 1, 1))
    throw std::runtime_error("GlContext: OSMesaMakeCurrent failed");
}

bool GlContext::hasExtension(const std::string& name) const {
  return std::binary_search(extensions_.begin(), extensions_.end(), name);
}

}  // namespace esvio::render

// LeakSanitizer: Mesa's OSMesa keeps the buffer of every OSMesaMakeCurrent call in a global list
// that no API frees (gallium/frontends/osmesa/osmesa.c, BufferList), so sanitized binaries that
// render report ~0.5 KiB "leaked" inside libOSMesa at exit. Suppress exactly that library; the
// hook is only consulted by LSan and links into every binary that uses GlContext.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }
