#pragma once
// Headless OpenGL context: OSMesa (Mesa's software rasteriser llvmpipe), core profile 3.3 or newer.
// No window system, X server or GPU is needed. One context is created per thread that renders and
// is shared by every Renderer on that thread; the renderers draw into their own framebuffer
// objects, so the context's own (OSMesa) colour buffer is a 1x1 dummy.
#include <memory>
#include <string>
#include <vector>

namespace esvio::render {

class GlContext {
 public:
  /// Creates the context and makes it current. Throws std::runtime_error when OSMesa cannot give a
  /// core-profile context of at least version 3.3.
  GlContext();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  /// Makes this context current on the calling thread (cheap when it already is).
  void makeCurrent();

  int majorVersion() const { return major_; }
  int minorVersion() const { return minor_; }
  const std::string& renderer() const { return renderer_; }  ///< e.g. "llvmpipe (LLVM 15...)"
  bool hasExtension(const std::string& name) const;
  /// glClipControl (GL 4.5 / ARB_clip_control) lets the renderer use a reversed floating-point
  /// depth buffer; without it a conventional depth mapping is used.
  bool hasClipControl() const { return has_clip_control_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int major_ = 0;
  int minor_ = 0;
  std::string renderer_;
  std::vector<std::string> extensions_;
  bool has_clip_control_ = false;
};

}  // namespace esvio::render
