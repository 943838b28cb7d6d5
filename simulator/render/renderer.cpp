#include "simulator/render/renderer.h"

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <vector>

#include <opencv2/imgproc.hpp>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "simulator/render/gl.h"
#include "simulator/render/shaders_internal.h"

namespace esvio::render {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

GLuint compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof(log), nullptr, log);
    glDeleteShader(s);
    throw std::runtime_error(std::string("Renderer: shader compilation failed: ") + log);
  }
  return s;
}

void checkGl(const char* where) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR)
    throw std::runtime_error(std::string("Renderer: OpenGL error 0x") + std::to_string(e) + " in " +
                             where);
}

// A linked program and its uniforms (-1 where the program does not use one: glUniform* then
// does nothing).
struct Program {
  GLuint id = 0;
  GLint u_M_to_C = -1, u_N_to_C = -1, u_proj = -1, u_tex = -1, u_has_tex = -1, u_kd = -1,
        u_to_light_C = -1, u_ambient = -1, u_directional = -1;
};
// An offscreen framebuffer: float colour attachments and a float depth buffer.
struct Target {
  Target(std::vector<GLenum> f, bool intensity)
      : formats(std::move(f)), intensity_first(intensity) {}
  std::vector<GLenum> formats;   ///< of the colour attachments, in location order
  bool intensity_first = false;  ///< attachment 0 is intensity (cleared to the background)
  GLuint fbo = 0, zbuffer = 0;
  std::vector<GLuint> colour;
  int w = 0, h = 0;
};

// Grows only: a pass draws into the lower-left w x h of the buffers (viewport) and reads that
// region back, so a larger buffer serves. Re-allocating the storage whenever the size changed
// (one renderer drawing two cameras whose virtual images differ in size, as the ground-truth
// feature tracker does) grew the process by ~5 MB per render under llvmpipe: 11 GB for a 60 s VGA
// run.
void ensureTarget(Target& t, int w, int h, int max_size) {
  if (w <= t.w && h <= t.h) return;
  w = std::max(w, t.w);
  h = std::max(h, t.h);
  if (w > max_size || h > max_size)
    throw std::runtime_error("Renderer: framebuffer " + std::to_string(w) + "x" +
                             std::to_string(h) + " exceeds GL limit " + std::to_string(max_size));
  if (!t.fbo) {
    glGenFramebuffers(1, &t.fbo);
    t.colour.resize(t.formats.size());
    glGenRenderbuffers(static_cast<GLsizei>(t.colour.size()), t.colour.data());
    glGenRenderbuffers(1, &t.zbuffer);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
  std::vector<GLenum> bufs;
  for (size_t i = 0; i < t.colour.size(); ++i) {
    glBindRenderbuffer(GL_RENDERBUFFER, t.colour[i]);
    glRenderbufferStorage(GL_RENDERBUFFER, t.formats[i], w, h);
    const GLenum at = GL_COLOR_ATTACHMENT0 + static_cast<GLenum>(i);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, at, GL_RENDERBUFFER, t.colour[i]);
    bufs.push_back(at);
  }
  glBindRenderbuffer(GL_RENDERBUFFER, t.zbuffer);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t.zbuffer);
  glDrawBuffers(static_cast<GLsizei>(bufs.size()), bufs.data());
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("Renderer: incomplete framebuffer");
  checkGl("ensureTarget");
  t.w = w;
  t.h = h;
}

void deleteTarget(Target& t) {
  if (!t.fbo) return;
  glDeleteFramebuffers(1, &t.fbo);
  glDeleteRenderbuffers(static_cast<GLsizei>(t.colour.size()), t.colour.data());
  glDeleteRenderbuffers(1, &t.zbuffer);
}

// Links a program from its stages (geometry optional) and looks its uniforms up.
Program link(const std::string& vs_src, const char* gs_src, const char* fs_src) {
  Program p;
  const GLuint vs = compile(GL_VERTEX_SHADER, vs_src.c_str());
  const GLuint gs = gs_src ? compile(GL_GEOMETRY_SHADER, gs_src) : 0;
  const GLuint fs = compile(GL_FRAGMENT_SHADER, fs_src);
  p.id = glCreateProgram();
  glAttachShader(p.id, vs);
  if (gs) glAttachShader(p.id, gs);
  glAttachShader(p.id, fs);
  glLinkProgram(p.id);
  glDeleteShader(vs);
  if (gs) glDeleteShader(gs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(p.id, GL_LINK_STATUS, &ok);
  if (!ok) throw std::runtime_error("Renderer: shader program link failed");
  p.u_M_to_C = glGetUniformLocation(p.id, "u_M_to_C");
  p.u_N_to_C = glGetUniformLocation(p.id, "u_N_to_C");
  p.u_proj = glGetUniformLocation(p.id, "u_proj");
  p.u_tex = glGetUniformLocation(p.id, "u_tex");
  p.u_has_tex = glGetUniformLocation(p.id, "u_has_tex");
  p.u_kd = glGetUniformLocation(p.id, "u_kd");
  p.u_to_light_C = glGetUniformLocation(p.id, "u_to_light_C");
  p.u_ambient = glGetUniformLocation(p.id, "u_ambient");
  p.u_directional = glGetUniformLocation(p.id, "u_directional");
  return p;
}

// The vertex shader with its outputs named for a fragment shader (no geometry stage between).
std::string vertexShaderWithoutGeometryStage() {
  std::string s = shaders::kVertexShader;
  for (std::size_t at = s.find("g_"); at != std::string::npos; at = s.find("g_", at + 2))
    s.replace(at, 2, "v_");
  return s;
}

}  // namespace

const char* toString(RendererOptions::TextureStorage storage) {
  switch (storage) {
    case RendererOptions::TextureStorage::kSrgb8:
      return "srgb8";
    case RendererOptions::TextureStorage::kLinearFloat:
      return "linear_float";
    case RendererOptions::TextureStorage::kLuminance:
      return "luminance";
  }
  return "?";
}

const char* toString(RendererOptions::DrawOrder order) {
  return order == RendererOptions::DrawOrder::kAsLoaded ? "as_loaded" : "front_to_back";
}

std::string RendererOptions::validate() const {
  if (supersampling < 1 || supersampling > 8) return "supersampling: must be in [1, 8]";
  if (!(near_m > 0.0)) return "near_m: must be > 0";
  if (max_virtual_size < 64) return "max_virtual_size: must be >= 64";
  if (!(max_anisotropy >= 1.0)) return "max_anisotropy: must be >= 1";
  if (!(texture_footprint_px >= 0.0) || !std::isfinite(texture_footprint_px))
    return "texture_footprint_px: must be >= 0 (0: one supersample)";
  return {};
}

namespace {
// sRGB 8-bit code -> linear, the IEC 61966-2-1 curve evaluated in double and rounded to float.
const std::array<float, 256> kSrgbToLinear = [] {
  std::array<float, 256> t{};
  for (int i = 0; i < 256; ++i) {
    const double c = i / 255.0;
    t[i] = static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
  }
  return t;
}();
}  // namespace

struct Renderer::Gpu {
  struct Part {
    GLuint vao = 0, vbo = 0, ebo = 0;
    GLsizei count = 0;
    size_t object = 0;
    GLuint texture = 0;
    Eigen::Vector3f kd = Eigen::Vector3f::Ones();
    Eigen::Vector3d centre_M = Eigen::Vector3d::Zero();  ///< bounding sphere, model frame
    double radius_M = 0.0;
  };
  Program combined, shading, plane;
  Target all_target{{GL_R32F, GL_R32F, GL_RGBA32F}, true};  ///< combined: intensity, depth, plane
  Target intensity_target{{GL_R32F}, true};                 ///< shading, at k x resolution
  Target plane_target{{GL_R32F, GL_RGBA32F}, false};        ///< plane pass: depth, plane
  cv::Mat fine_intensity;  ///< read-back buffer of the supersampled pass, reused
  std::vector<const Part*> visible;
  /// DrawOrder::kFrontToBack: (encloses the camera, distance, scene-order index, part); the
  /// index makes the order total, so the part pointer is never compared.
  std::vector<std::tuple<bool, double, size_t, const Part*>> draw_keys;
  std::vector<Part> parts;
  std::vector<Eigen::Matrix4d> M_to_W;  ///< per object, scale included
  std::vector<GLuint> textures;
  int max_size = 0;
  bool reverse_z = false;
  PFNGLCLIPCONTROLPROC clip_control = nullptr;  ///< not exported by libOSMesa: looked up
  Lighting lighting;
  float background = 0.0f;
};

/// A bilinear lookup fixed by the camera: top-left sample index (-1: no surface ray) and the
/// fractions, exactly those bilinearTaps() gives (p - floor(p) of a float p is exact in a float,
/// so the lookups are the same bit for bit).
struct Renderer::Tap {
  int32_t index = -1;
  float a = 0.0f, b = 0.0f;
};

struct Renderer::UndistortMap {
  int width = 0, height = 0;  ///< of the undistorted (virtual pinhole) image
  core::Vec4 F = core::Vec4::Zero();
  cv::Mat map;  ///< CV_32FC2 per output pixel: position in the virtual image, NaN = none
  /// With fine_resampling: CV_32FC2 per half output pixel ((2h - 1) x (2w - 1)): position in
  /// the virtual image's half-pixel grid (twice the virtual pixel position), NaN = none.
  cv::Mat map_half;
  /// The bilinear taps of map (into the virtual image) and of map_half (into its half-pixel
  /// grid, (2 height - 1) x (2 width - 1)), computed once: they depend on the camera only.
  std::vector<Tap> taps, taps_half;
  /// Per output pixel, for its depth: the virtual pixel nearest to its map position (index,
  /// -1 = no surface ray) and its normalised ray (xn, yn) = (map - c) / f in double, the values
  /// finish() computed per pixel per render before 2026-12-25.
  struct DepthTap {
    int32_t nearest = -1;
    double xn = 0.0, yn = 0.0;
  };
  std::vector<DepthTap> depth_taps;
};

Renderer::Renderer(std::shared_ptr<GlContext> context, const Scene& scene,
                   const RendererOptions& options)
    : context_(std::move(context)), options_(options), gpu_(std::make_unique<Gpu>()) {
  if (const std::string e = options_.validate(); !e.empty())
    throw std::invalid_argument("RendererOptions." + e);
  if (!context_) throw std::invalid_argument("Renderer: null GlContext");
  if (const std::string e = scene.lighting.validate(); !e.empty())
    throw std::invalid_argument("Scene." + e);
  context_->makeCurrent();
  Gpu& g = *gpu_;
  g.lighting = scene.lighting;
  g.background = static_cast<float>(scene.background);
  if (context_->hasClipControl())
    g.clip_control = reinterpret_cast<PFNGLCLIPCONTROLPROC>(OSMesaGetProcAddress("glClipControl"));
  g.reverse_z = g.clip_control != nullptr;
  GLint max_rb = 0, max_vp[2] = {0, 0};
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_vp);
  g.max_size = std::min({max_rb, max_vp[0], max_vp[1]});

  g.combined = link(shaders::kVertexShader, shaders::geometryShader(true).c_str(),
                    shaders::fragmentShader(true, true).c_str());
  g.shading = link(vertexShaderWithoutGeometryStage(), nullptr,
                   shaders::fragmentShader(true, false).c_str());
  g.plane = link(shaders::kVertexShader, shaders::geometryShader(false).c_str(),
                 shaders::fragmentShader(false, true).c_str());

  // Textures: sRGB storage so that sampling and mipmapping happen on linear values.
  const bool aniso = context_->hasExtension("GL_EXT_texture_filter_anisotropic") ||
                     context_->hasExtension("GL_ARB_texture_filter_anisotropic");
  float max_aniso = 1.0f;
  if (aniso) glGetFloatv(GL_MAX_TEXTURE_MAX_ANISOTROPY_EXT, &max_aniso);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  // TextureStorage::kLuminance: a texture whose every user has a grey diffuse colour and grey
  // vertex colours only enters the image through its luminance: Y(kd c t) = kd c Y(t) for grey
  // kd c, and filtering is linear, so Y(filter(t)) = filter(Y(t)). Such a texture is stored as
  // one float channel (the Rec. 709 luminance of the driver's own sRGB mip levels, read back and
  // decoded with the exact curve) swizzled to (Y, Y, Y, 1): the image of kLinearFloat to float
  // rounding, and a fetch llvmpipe does 25-30 % faster than three sRGB channels. llvmpipe's own
  // sRGB8 sampling (kSrgb8) approximates the curve: its images are up to 0.7 % off
  // (tests/sim_render/test_luminance_textures.cpp, simulator/README.md).
  std::vector<char> grey_only(scene.textures.size(), 0), coloured(scene.textures.size(), 0);
  auto grey = [](const Eigen::Vector3f& c) { return c[0] == c[1] && c[1] == c[2]; };
  for (const SceneObject& obj : scene.objects)
    for (const MeshPart& p : obj.model.parts) {
      const Material& mat = obj.model.materials.at(static_cast<size_t>(p.material));
      if (mat.texture < 0 || p.uvs.empty()) continue;
      bool ok = grey(mat.diffuse);
      for (size_t v = 0; ok && v < p.colours.size(); ++v) ok = grey(p.colours[v]);
      (ok ? grey_only : coloured).at(static_cast<size_t>(mat.texture)) = 1;
    }
  for (size_t i = 0; i < grey_only.size(); ++i) grey_only[i] = grey_only[i] && !coloured[i];
  // RendererOptions::texture_footprint_px: one mip level per doubling of the footprint over the
  // supersample spacing 1 / k (only the supersampled passes draw at k; at k = 1 the bias is 0).
  const float lod_bias = static_cast<float>(
      std::max(0.0, options_.texture_footprint_px > 0.0
                        ? std::log2(options_.supersampling * options_.texture_footprint_px)
                        : 0.0));
  for (size_t i = 0; i < scene.textures.size(); ++i) {
    cv::Mat img = scene.textures.image(static_cast<int>(i));
    if (!img.isContinuous()) img = img.clone();
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_SRGB8, img.cols, img.rows, 0, GL_RGB, GL_UNSIGNED_BYTE,
                 img.data);
    glGenerateMipmap(GL_TEXTURE_2D);
    const bool luminance =
        options_.textures == RendererOptions::TextureStorage::kLuminance && grey_only[i];
    if (luminance || options_.textures == RendererOptions::TextureStorage::kLinearFloat) {
      // The driver's mip levels, read back as stored (pixel transfers do not decode sRGB) and
      // decoded with the exact curve, as one luminance channel or as linear RGB.
      const GLuint srgb = tex;
      const int channels = luminance ? 1 : 3;
      std::vector<std::vector<float>> levels;
      std::vector<std::pair<int, int>> sizes;
      std::vector<unsigned char> raw;
      for (int level = 0;; ++level) {
        GLint w = 0, h = 0;
        glGetTexLevelParameteriv(GL_TEXTURE_2D, level, GL_TEXTURE_WIDTH, &w);
        glGetTexLevelParameteriv(GL_TEXTURE_2D, level, GL_TEXTURE_HEIGHT, &h);
        if (w <= 0 || h <= 0) break;
        const size_t n = static_cast<size_t>(w) * h;
        raw.resize(n * 3);
        glGetTexImage(GL_TEXTURE_2D, level, GL_RGB, GL_UNSIGNED_BYTE, raw.data());
        std::vector<float> out(n * channels);
        for (size_t k = 0; k < n; ++k) {
          const float r = kSrgbToLinear[raw[3 * k]], g1 = kSrgbToLinear[raw[3 * k + 1]],
                      b1 = kSrgbToLinear[raw[3 * k + 2]];
          if (luminance) {
            out[k] = 0.2126f * r + 0.7152f * g1 + 0.0722f * b1;
          } else {
            out[3 * k] = r;
            out[3 * k + 1] = g1;
            out[3 * k + 2] = b1;
          }
        }
        levels.push_back(std::move(out));
        sizes.emplace_back(w, h);
        if (w == 1 && h == 1) break;
      }
      glGenTextures(1, &tex);
      glBindTexture(GL_TEXTURE_2D, tex);
      for (size_t level = 0; level < levels.size(); ++level)
        glTexImage2D(GL_TEXTURE_2D, static_cast<GLint>(level), luminance ? GL_R32F : GL_RGB32F,
                     sizes[level].first, sizes[level].second, 0, luminance ? GL_RED : GL_RGB,
                     GL_FLOAT, levels[level].data());
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, static_cast<GLint>(levels.size()) - 1);
      if (luminance) {
        const GLint swizzle[4] = {GL_RED, GL_RED, GL_RED, GL_ONE};
        glTexParameteriv(GL_TEXTURE_2D, GL_TEXTURE_SWIZZLE_RGBA, swizzle);
      }
      glDeleteTextures(1, &srgb);
      luminance_textures_ += luminance ? 1 : 0;
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    if (lod_bias > 0.0f) glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_LOD_BIAS, lod_bias);
    if (aniso)
      glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY_EXT,
                      std::min(max_aniso, static_cast<float>(options_.max_anisotropy)));
    g.textures.push_back(tex);
  }
  checkGl("texture upload");

  // Meshes: interleaved pos(3) normal(3) uv(2) colour(3).
  constexpr int kStride = 11;
  for (size_t oi = 0; oi < scene.objects.size(); ++oi) {
    const SceneObject& obj = scene.objects[oi];
    Eigen::Matrix4d M = obj.T_MtoW.matrix();
    M.topLeftCorner<3, 3>() = M.topLeftCorner<3, 3>() * obj.scale.asDiagonal();
    g.M_to_W.push_back(M);
    for (const MeshPart& p : obj.model.parts) {
      std::vector<float> v(p.positions.size() * kStride);
      for (size_t i = 0; i < p.positions.size(); ++i) {
        float* d = &v[i * kStride];
        for (int j = 0; j < 3; ++j) d[j] = p.positions[i][j];
        for (int j = 0; j < 3; ++j) d[3 + j] = p.normals[i][j];
        d[6] = p.uvs.empty() ? 0.0f : p.uvs[i].x();
        d[7] = p.uvs.empty() ? 0.0f : p.uvs[i].y();
        for (int j = 0; j < 3; ++j) d[8 + j] = p.colours.empty() ? 1.0f : p.colours[i][j];
      }
      Gpu::Part part;
      part.object = oi;
      part.count = static_cast<GLsizei>(p.indices.size());
      if (!p.positions.empty()) {
        // Sphere around the box centre: not the smallest, but cheap and conservative.
        Eigen::Vector3f lo = p.positions.front(), hi = lo;
        for (const Eigen::Vector3f& x : p.positions) {
          lo = lo.cwiseMin(x);
          hi = hi.cwiseMax(x);
        }
        part.centre_M = (0.5 * (lo + hi)).cast<double>();
        for (const Eigen::Vector3f& x : p.positions)
          part.radius_M = std::max(part.radius_M, (x.cast<double>() - part.centre_M).norm());
        part.radius_M = part.radius_M * (1.0 + 1e-6) + 1e-9;  // float rounding of the vertices
      }
      const Material& mat = obj.model.materials.at(static_cast<size_t>(p.material));
      part.kd = mat.diffuse;
      // A texture without texture coordinates cannot be mapped: use the plain colour.
      if (mat.texture >= 0 && !p.uvs.empty())
        part.texture = g.textures.at(static_cast<size_t>(mat.texture));
      glGenVertexArrays(1, &part.vao);
      glBindVertexArray(part.vao);
      glGenBuffers(1, &part.vbo);
      glBindBuffer(GL_ARRAY_BUFFER, part.vbo);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(),
                   GL_STATIC_DRAW);
      glGenBuffers(1, &part.ebo);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, part.ebo);
      glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                   static_cast<GLsizeiptr>(p.indices.size() * sizeof(std::uint32_t)),
                   p.indices.data(), GL_STATIC_DRAW);
      const GLsizei stride = kStride * sizeof(float);
      const int sizes[4] = {3, 3, 2, 3};
      size_t offset = 0;
      for (GLuint a = 0; a < 4; ++a) {
        glEnableVertexAttribArray(a);
        glVertexAttribPointer(a, sizes[a], GL_FLOAT, GL_FALSE, stride,
                              reinterpret_cast<const void*>(offset * sizeof(float)));
        offset += static_cast<size_t>(sizes[a]);
      }
      glBindVertexArray(0);
      g.parts.push_back(part);
    }
  }
  checkGl("mesh upload");
}

Renderer::~Renderer() {
  if (!gpu_ || !context_) return;
  context_->makeCurrent();
  Gpu& g = *gpu_;
  for (auto& p : g.parts) {
    glDeleteVertexArrays(1, &p.vao);
    glDeleteBuffers(1, &p.vbo);
    glDeleteBuffers(1, &p.ebo);
  }
  if (!g.textures.empty())
    glDeleteTextures(static_cast<GLsizei>(g.textures.size()), g.textures.data());
  deleteTarget(g.all_target);
  deleteTarget(g.intensity_target);
  deleteTarget(g.plane_target);
  glDeleteProgram(g.combined.id);
  glDeleteProgram(g.shading.id);
  glDeleteProgram(g.plane.id);
}

namespace {

// Camera (OpenCV) to clip coordinates for a w x h pinhole image with intrinsics F. Pixel centre u
// must fall on window x = u + 0.5, i.e. x_ndc = 2 (u + 0.5) / w - 1 with u = fx X/Z + cx:
//   x_clip = (2 fx / w) X + (2 (cx + 0.5) / w - 1) Z,  w_clip = Z  (same for y with fy, cy, h).
// Window row 0 is then image row v = 0, so glReadPixels returns the image top row first (the
// image is "upside down" for GL, which only flips the winding; culling is off).
// Depth: reversed, infinite far: z_clip = near, so z_ndc = near / Z in (0, 1] (glClipControl
// ZERO_TO_ONE, depth test GREATER). Fallback without clip control: z_ndc = 1 - 2 near / Z.
Eigen::Matrix4d projection(int w, int h, const core::Vec4& F, double near, bool reverse_z) {
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * F[0] / w;
  P(0, 2) = 2.0 * (F[2] + 0.5) / w - 1.0;
  P(1, 1) = 2.0 * F[1] / h;
  P(1, 2) = 2.0 * (F[3] + 0.5) / h - 1.0;
  if (reverse_z) {
    P(2, 3) = near;
  } else {
    P(2, 2) = 1.0;
    P(2, 3) = -2.0 * near;
  }
  P(3, 2) = 1.0;
  return P;
}

// Depth along the ray (xn, yn, 1) from a sample's plane n . X = d; the sample's own
// interpolated z when the plane is unknown or seen edge-on.
inline float planeDepth(const cv::Vec4f& plane, float z_sample, double xn, double yn) {
  if (!(z_sample < kInf)) return kInf;
  const double den = plane[0] * xn + plane[1] * yn + plane[2];
  const double z = plane[3] / den;
  // Edge-on (|n . r| tiny) or inconsistent (wrong side): trust the interpolated value.
  if (!(std::abs(den) > 1e-6) || !(z > 0.0) || std::abs(z - z_sample) > 0.5 * z_sample)
    return z_sample;
  return static_cast<float>(z);
}

}  // namespace

struct Renderer::Samples {
  cv::Mat intensity;  ///< CV_32FC1
  cv::Mat half;       ///< CV_32FC1 (2h - 1) x (2w - 1) when asked for, else empty
  cv::Mat depth;      ///< CV_32FC1, +inf = none
  cv::Mat plane;      ///< CV_32FC4 (n, d) of the representative sample
  /// With the separate depth pass: the k x k samples as read back, whose box averages
  /// (intensity, half) are left to boxes(), off the GL thread. Else empty.
  cv::Mat fine;
  int k = 1, width = 0, height = 0;
  bool want_half = false;
};

namespace {
// Box averages of k x k fine samples (k even) starting at every (k/2)-th fine sample: the
// footprint of an output pixel centred at each half output pixel. Fine sample i covers output
// coordinates centred at (i + 0.5) / k - 0.5, so the box starting at fine (k/2) i is centred at
// ((k/2) i + k/2) / k - 0.5 = i / 2. Summed in float in a fixed order (deterministic).
// The row sums go to a per-thread scratch buffer, reused between renders on that thread (finish()
// may run on any thread).
void halfPixelBoxes(const cv::Mat& fine, int k, int width, int height, cv::Mat* half) {
  const int s = k / 2, hw = 2 * width - 1, hh = 2 * height - 1;
  thread_local cv::Mat scratch;
  cv::Mat* rows = &scratch;
  rows->create(fine.rows, hw, CV_32FC1);  // horizontal k-sums at stride s
  for (int y = 0; y < fine.rows; ++y) {
    const float* f = fine.ptr<float>(y);
    float* r = rows->ptr<float>(y);
    if (k == 2) {
      // The general sum below for k = 2 (stride 1), in the same order (0 + a + b: the same bits,
      // signed zeros included), in a form the compiler vectorises.
      for (int i = 0; i < hw; ++i) r[i] = (0.0f + f[i]) + f[i + 1];
      continue;
    }
    for (int i = 0; i < hw; ++i) {
      float sum = 0.0f;
      for (int d = 0; d < k; ++d) sum += f[s * i + d];
      r[i] = sum;
    }
  }
  half->create(hh, hw, CV_32FC1);
  const float inv = 1.0f / static_cast<float>(k * k);
  for (int j = 0; j < hh; ++j) {
    float* o = half->ptr<float>(j);
    for (int i = 0; i < hw; ++i) o[i] = 0.0f;
    for (int d = 0; d < k; ++d) {
      const float* r = rows->ptr<float>(s * j + d);
      for (int i = 0; i < hw; ++i) o[i] += r[i];
    }
    for (int i = 0; i < hw; ++i) o[i] *= inv;
  }
}

// Bilinear lookup taps at (px, py) of a w x h image, clamped to it; invalid for a non-finite
// position (no surface ray).
struct Bilinear {
  bool valid = false;
  int x0 = 0, y0 = 0;
  double a = 0.0, b = 0.0;
};
Bilinear bilinearTaps(const cv::Vec2f& p, int w, int h) {
  Bilinear t;
  const double px = p[0], py = p[1];
  if (!(std::isfinite(px) && std::isfinite(py))) return t;
  t.valid = true;
  t.x0 = std::clamp(static_cast<int>(std::floor(px)), 0, w - 2);
  t.y0 = std::clamp(static_cast<int>(std::floor(py)), 0, h - 2);
  t.a = std::clamp(px - t.x0, 0.0, 1.0);
  t.b = std::clamp(py - t.y0, 0.0, 1.0);
  return t;
}
// Bilinear lookup in double precision at precomputed taps (img continuous, of the taps' width).
template <class T>
float bilinearSample(const cv::Mat& img, const T& t) {
  const float* i0 = img.ptr<float>() + t.index;
  const float* i1 = i0 + img.cols;
  const double a = t.a, b = t.b;
  return static_cast<float>((1 - a) * (1 - b) * i0[0] + a * (1 - b) * i0[1] + (1 - a) * b * i1[0] +
                            a * b * i1[1]);
}

// bilinearSample() at n taps into out (taps with index < 0 left as they are). With SSE2 two taps
// at a time in double lanes: the same IEEE operations in the same order per lane (the weights
// (1 - a)(1 - b), a(1 - b), (1 - a) b, a b, then the sum left to right), so the same floats.
template <class T>
void bilinearSamples(const cv::Mat& img, const T* taps, size_t n, float* out) {
  size_t i = 0;
#if defined(__SSE2__)
  const float* base = img.ptr<float>();
  const size_t cols = static_cast<size_t>(img.cols);
  const __m128d one = _mm_set1_pd(1.0);
  for (; i + 1 < n; i += 2) {
    const T& t0 = taps[i];
    const T& t1 = taps[i + 1];
    if (t0.index < 0 || t1.index < 0) {
      for (size_t j = i; j < i + 2; ++j)
        if (taps[j].index >= 0) out[j] = bilinearSample(img, taps[j]);
      continue;
    }
    const float* p0 = base + t0.index;
    const float* p1 = base + t1.index;
    const __m128d a = _mm_set_pd(t1.a, t0.a), b = _mm_set_pd(t1.b, t0.b);
    const __m128d oma = _mm_sub_pd(one, a), omb = _mm_sub_pd(one, b);
    const __m128d v00 = _mm_set_pd(p1[0], p0[0]), v01 = _mm_set_pd(p1[1], p0[1]);
    const __m128d v10 = _mm_set_pd(p1[cols], p0[cols]),
                  v11 = _mm_set_pd(p1[cols + 1], p0[cols + 1]);
    __m128d r = _mm_mul_pd(_mm_mul_pd(oma, omb), v00);
    r = _mm_add_pd(r, _mm_mul_pd(_mm_mul_pd(a, omb), v01));
    r = _mm_add_pd(r, _mm_mul_pd(_mm_mul_pd(oma, b), v10));
    r = _mm_add_pd(r, _mm_mul_pd(_mm_mul_pd(a, b), v11));
    const __m128 f = _mm_cvtpd_ps(r);
    out[i] = _mm_cvtss_f32(f);
    out[i + 1] = _mm_cvtss_f32(_mm_shuffle_ps(f, f, 1));
  }
#endif
  for (; i < n; ++i)
    if (taps[i].index >= 0) out[i] = bilinearSample(img, taps[i]);
}

// The output image at the even positions of the half-pixel image.
void evenPositions(const cv::Mat& half, cv::Mat* out) {
  const int w = (half.cols + 1) / 2, h = (half.rows + 1) / 2;
  out->create(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y) {
    const float* src = half.ptr<float>(2 * y);
    float* dst = out->ptr<float>(y);
    for (int x = 0; x < w; ++x) dst[x] = src[2 * x];
  }
}
}  // namespace

Renderer::Samples Renderer::renderSamples(const core::Pose& T_CtoW, int width, int height,
                                          const core::Vec4& F, bool want_half) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("Renderer: image size must be > 0");
  if (!(F.allFinite() && F[0] > 0.0 && F[1] > 0.0))
    throw std::invalid_argument("Renderer: intrinsics must be finite with fx, fy > 0");
  const int k = options_.supersampling;
  context_->makeCurrent();
  Gpu& g = *gpu_;
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glEnable(GL_DEPTH_TEST);
  if (g.reverse_z) {
    g.clip_control(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glDepthFunc(GL_GREATER);
  } else {
    glDepthFunc(GL_LESS);
  }
  const core::Pose T_WtoC = T_CtoW.inverse();
  const Eigen::Matrix4d T_WtoC_m = T_WtoC.matrix();

  // Frustum culling, once for all passes: the four side planes of the view pyramid in the camera
  // frame (Gribb & Hartmann: clip-space -w <= x, y <= w is row3 +- row0, row3 +- row1 of P),
  // normalised so that a . [c; 1] is a distance. They do not depend on k (the finer grid covers
  // the same image area). Their intersection lies in front of the camera; near and far are left
  // to GL (a part beyond them is drawn and clipped: conservative).
  stats_ = RenderStats{};
  g.visible.clear();
  {
    const Eigen::Matrix4d P_d = projection(width, height, F, options_.near_m, g.reverse_z);
    Eigen::Matrix<double, 4, 4> planes;
    planes.row(0) = P_d.row(3) + P_d.row(0);
    planes.row(1) = P_d.row(3) - P_d.row(0);
    planes.row(2) = P_d.row(3) + P_d.row(1);
    planes.row(3) = P_d.row(3) - P_d.row(1);
    for (int i = 0; i < 4; ++i) planes.row(i) /= planes.row(i).head<3>().norm();
    size_t last_tested = static_cast<size_t>(-1);
    Eigen::Matrix4d M_to_C = Eigen::Matrix4d::Identity();
    double scale_C = 1.0;
    const bool sort = options_.draw_order == RendererOptions::DrawOrder::kFrontToBack;
    g.draw_keys.clear();
    for (const Gpu::Part& p : g.parts) {
      if (p.object != last_tested) {
        M_to_C = T_WtoC_m * g.M_to_W[p.object];
        scale_C = M_to_C.topLeftCorner<3, 3>().colwise().norm().maxCoeff();  // R diag(s): max s
        last_tested = p.object;
      }
      const Eigen::Vector4d c_C = M_to_C * p.centre_M.homogeneous();
      const double r = p.radius_M * scale_C;
      if (options_.frustum_culling && ((planes * c_C).array() < -r).any()) {
        ++stats_.parts_culled;
        continue;
      }
      ++stats_.parts_drawn;
      stats_.triangles_drawn += static_cast<std::size_t>(p.count / 3);
      if (sort) {
        // (encloses the camera, distance, scene order, part): a total order, so the result
        // does not depend on the sort algorithm. The enclosing parts keep the scene's order among
        // themselves, so that where a room's own surfaces meet (an exact depth tie) the same one
        // wins as before.
        const double dist = c_C.head<3>().norm();
        const bool encloses = dist <= r;
        g.draw_keys.push_back({encloses, encloses ? 0.0 : dist, g.visible.size(), &p});
      }
      g.visible.push_back(&p);
    }
    if (sort) {
      std::sort(g.draw_keys.begin(), g.draw_keys.end());
      for (size_t j = 0; j < g.draw_keys.size(); ++j) {
        stats_.parts_moved += std::get<2>(g.draw_keys[j]) != j ? 1 : 0;
        g.visible[j] = std::get<3>(g.draw_keys[j]);
      }
    }
  }

  // One pass of program `prog` into target `t` (already sized) for a w x h image with
  // intrinsics Fp.
  auto pass = [&](const Program& prog, Target& t, int w, int h, const core::Vec4& Fp) {
    glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
    glViewport(0, 0, w, h);
    const float clear_i[4] = {g.background, 0, 0, 0};
    const float clear_0[4] = {0, 0, 0, 0};  // depth 0 = no surface, turned into +inf below
    for (size_t i = 0; i < t.colour.size(); ++i)
      glClearBufferfv(GL_COLOR, static_cast<GLint>(i),
                      (i == 0 && t.intensity_first) ? clear_i : clear_0);
    const float clear_depth = g.reverse_z ? 0.0f : 1.0f;
    glClearBufferfv(GL_DEPTH, 0, &clear_depth);
    glUseProgram(prog.id);
    const Eigen::Matrix4f P = projection(w, h, Fp, options_.near_m, g.reverse_z).cast<float>();
    glUniformMatrix4fv(prog.u_proj, 1, GL_FALSE, P.data());  // Eigen is column-major like GL
    const Eigen::Vector3f to_light_C = (T_WtoC.R() * -g.lighting.direction_inW).cast<float>();
    glUniform3fv(prog.u_to_light_C, 1, to_light_C.data());
    glUniform1f(prog.u_ambient, static_cast<float>(g.lighting.ambient));
    glUniform1f(prog.u_directional, static_cast<float>(g.lighting.directional));
    glUniform1i(prog.u_tex, 0);
    glActiveTexture(GL_TEXTURE0);
    size_t last_object = static_cast<size_t>(-1);
    for (const Gpu::Part* p : g.visible) {
      if (p->object != last_object) {
        const Eigen::Matrix4d M_to_C = T_WtoC_m * g.M_to_W[p->object];
        const Eigen::Matrix3f N_to_C =
            M_to_C.topLeftCorner<3, 3>().inverse().transpose().cast<float>();
        const Eigen::Matrix4f M_to_C_f = M_to_C.cast<float>();
        glUniformMatrix4fv(prog.u_M_to_C, 1, GL_FALSE, M_to_C_f.data());
        glUniformMatrix3fv(prog.u_N_to_C, 1, GL_FALSE, N_to_C.data());
        last_object = p->object;
      }
      glUniform3fv(prog.u_kd, 1, p->kd.data());
      glUniform1i(prog.u_has_tex, p->texture ? 1 : 0);
      glBindTexture(GL_TEXTURE_2D, p->texture);
      glBindVertexArray(p->vao);
      glDrawElements(GL_TRIANGLES, p->count, GL_UNSIGNED_INT, nullptr);
    }
    glBindVertexArray(0);
  };
  auto read = [](GLenum attachment, GLenum format, cv::Mat& m) {
    glReadBuffer(attachment);
    glReadPixels(0, 0, m.cols, m.rows, format, GL_FLOAT, m.data);
  };

  Samples out;
  out.depth.create(height, width, CV_32FC1);
  out.plane.create(height, width, CV_32FC4);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  if (k == 1) {
    // One pass gives everything.
    ensureTarget(g.all_target, width, height, g.max_size);
    pass(g.combined, g.all_target, width, height, F);
    out.intensity.create(height, width, CV_32FC1);
    read(GL_COLOR_ATTACHMENT0, GL_RED, out.intensity);
    read(GL_COLOR_ATTACHMENT1, GL_RED, out.depth);
    read(GL_COLOR_ATTACHMENT2, GL_RGBA, out.plane);
  } else if (!options_.separate_depth_pass) {
    // All of it at k x k samples; the representative sample (k/2, k/2) gives the pixel its plane,
    // evaluated on the ray of the output pixel centre.
    const int W = width * k, H = height * k;
    const core::Vec4 Fk(k * F[0], k * F[1], k * (F[2] + 0.5) - 0.5, k * (F[3] + 0.5) - 0.5);
    ensureTarget(g.all_target, W, H, g.max_size);
    pass(g.combined, g.all_target, W, H, Fk);
    cv::Mat fine_depth(H, W, CV_32FC1), fine_plane(H, W, CV_32FC4);
    g.fine_intensity.create(H, W, CV_32FC1);
    read(GL_COLOR_ATTACHMENT0, GL_RED, g.fine_intensity);
    read(GL_COLOR_ATTACHMENT1, GL_RED, fine_depth);
    read(GL_COLOR_ATTACHMENT2, GL_RGBA, fine_plane);
    fine_depth.setTo(kInf, fine_depth <= 0.0f);
    const bool half = want_half && k % 2 == 0;
    if (half) {
      halfPixelBoxes(g.fine_intensity, k, width, height, &out.half);
      evenPositions(out.half, &out.intensity);
    } else {
      out.intensity.create(height, width, CV_32FC1);
    }
    const double inv_n = 1.0 / (k * k);
    for (int y = 0; y < height; ++y) {
      const double yn = (y - F[3]) / F[1];
      for (int x = 0; x < width; ++x) {
        if (!half) {
          double sum = 0.0;
          for (int dy = 0; dy < k; ++dy) {
            const float* pi = g.fine_intensity.ptr<float>(y * k + dy) + x * k;
            for (int dx = 0; dx < k; ++dx) sum += pi[dx];
          }
          out.intensity.at<float>(y, x) = static_cast<float>(sum * inv_n);
        }
        const int ry = y * k + k / 2, rx = x * k + k / 2;
        const cv::Vec4f& pl = fine_plane.at<cv::Vec4f>(ry, rx);
        out.plane.at<cv::Vec4f>(y, x) = pl;
        out.depth.at<float>(y, x) =
            planeDepth(pl, fine_depth.at<float>(ry, rx), (x - F[2]) / F[0], yn);
      }
    }
  } else {
    // Intensity needs the k x k samples; depth and plane are taken at the output pixel centre,
    // so they come from a second, light pass at output resolution (the geometry stage that
    // computes planes runs there only, and k^2 fewer plane and depth samples are written and
    // read back). A k-times finer grid over the same image area: output pixel u spans
    // [u - 0.5, u + 0.5], so fine pixel i has its centre at u = (i + 0.5) / k - 0.5, i.e.
    // u_fine = k (u + 0.5) - 0.5.
    const int W = width * k, H = height * k;
    const core::Vec4 Fk(k * F[0], k * F[1], k * (F[2] + 0.5) - 0.5, k * (F[3] + 0.5) - 0.5);
    ensureTarget(g.intensity_target, W, H, g.max_size);
    pass(g.shading, g.intensity_target, W, H, Fk);
    // Its own matrix, not a reused buffer: the box averages are made by finish(), possibly on
    // another thread while this one draws the next view.
    out.fine.create(H, W, CV_32FC1);
    read(GL_COLOR_ATTACHMENT0, GL_RED, out.fine);
    ensureTarget(g.plane_target, width, height, g.max_size);
    pass(g.plane, g.plane_target, width, height, F);
    read(GL_COLOR_ATTACHMENT0, GL_RED, out.depth);
    read(GL_COLOR_ATTACHMENT1, GL_RGBA, out.plane);
    out.k = k;
    out.width = width;
    out.height = height;
    out.want_half = want_half && k % 2 == 0;
  }
  checkGl("render");
  out.depth.setTo(kInf, out.depth <= 0.0f);
  return out;
}

namespace {
// The k x k box averages of a view whose samples were read back (Samples::fine): the output
// intensity and, when asked for, the half-pixel image (an integer factor: INTER_AREA is the exact
// box filter). Touches no shared state (per-thread scratch).
void boxes(int k, cv::Mat* fine, int width, int height, bool want_half, cv::Mat* intensity,
           cv::Mat* half) {
  if (fine->empty()) return;
  if (want_half) {
    halfPixelBoxes(*fine, k, width, height, half);
    evenPositions(*half, intensity);
  } else {
    cv::resize(*fine, *intensity, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  }
  fine->release();
}
}  // namespace

struct Renderer::Drawn::Data {
  const Renderer* renderer = nullptr;  ///< that drew it (its lens map is the renderer's)
  Samples samples;
  const UndistortMap* map = nullptr;  ///< null: the pinhole view is the output
  bool no_surface_rays = false;       ///< the camera's map is empty: black image, no depth
  int width = 0, height = 0;          ///< of the output image
};

Renderer::Drawn::Drawn() = default;
Renderer::Drawn::~Drawn() = default;
Renderer::Drawn::Drawn(Drawn&&) noexcept = default;
Renderer::Drawn& Renderer::Drawn::operator=(Drawn&&) noexcept = default;

Renderer::Drawn Renderer::drawPinhole(const core::Pose& T_CtoW, int width, int height,
                                      const core::Vec4& F) {
  Drawn d;
  d.data_ = std::make_unique<Drawn::Data>();
  d.data_->renderer = this;
  d.data_->samples = renderSamples(T_CtoW, width, height, F, options_.half_pixel_intensity);
  d.data_->width = width;
  d.data_->height = height;
  return d;
}

RenderResult Renderer::renderPinhole(const core::Pose& T_CtoW, int width, int height,
                                     const core::Vec4& F) {
  return finish(drawPinhole(T_CtoW, width, height, F));
}

const Renderer::UndistortMap& Renderer::undistortMap(const core::CameraModel& cam) {
  const core::Vec4& F = cam.intrinsics();
  const core::Vec4& D = cam.distortion();
  const auto key = std::make_tuple(cam.width(), cam.height(), static_cast<int>(cam.model()), F[0],
                                   F[1], F[2], F[3], D[0], D[1], D[2], D[3]);
  if (auto it = maps_.find(key); it != maps_.end()) return *it->second;

  const int w = cam.width(), h = cam.height();
  std::vector<core::Vec2> xn(static_cast<size_t>(w) * h);
  std::vector<char> ok(xn.size(), 0);
  double xmin = std::numeric_limits<double>::infinity(), ymin = xmin, xmax = -xmin, ymax = -xmin;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!cam.undistort(core::Vec2(u, v), &xn[i]) || !xn[i].allFinite()) continue;
      ok[i] = 1;
      xmin = std::min(xmin, xn[i].x());
      xmax = std::max(xmax, xn[i].x());
      ymin = std::min(ymin, xn[i].y());
      ymax = std::max(ymax, xn[i].y());
    }
  }
  auto m = std::make_unique<UndistortMap>();
  m->map.create(h, w, CV_32FC2);
  m->map.setTo(cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
  if (xmax >= xmin) {
    // The virtual camera keeps the real focal lengths (same resolution at the image centre) unless
    // the undistorted field of view would exceed max_virtual_size; 2 px of margin on each side
    // keep the bilinear footprint inside the image.
    constexpr double kMargin = 2.0;
    const double span = std::max(F[0] * (xmax - xmin), F[1] * (ymax - ymin));
    const double s = std::min(1.0, (options_.max_virtual_size - 2 * kMargin - 1) / span);
    m->F = core::Vec4(s * F[0], s * F[1], kMargin - s * F[0] * xmin, kMargin - s * F[1] * ymin);
    m->width = static_cast<int>(std::ceil(s * F[0] * (xmax - xmin) + 2 * kMargin)) + 1;
    m->height = static_cast<int>(std::ceil(s * F[1] * (ymax - ymin) + 2 * kMargin)) + 1;
    for (int v = 0; v < h; ++v) {
      auto* row = m->map.ptr<cv::Vec2f>(v);
      for (int u = 0; u < w; ++u) {
        const size_t i = static_cast<size_t>(v) * w + u;
        if (!ok[i]) continue;
        row[u] = cv::Vec2f(static_cast<float>(m->F[0] * xn[i].x() + m->F[2]),
                           static_cast<float>(m->F[1] * xn[i].y() + m->F[3]));
      }
    }
    if (options_.fine_resampling && options_.supersampling % 2 == 0) {
      // Half output pixel (i / 2, j / 2) -> twice its virtual pixel position (the virtual
      // image's half-pixel grid); the even positions are the output pixels' own rays.
      m->map_half.create(2 * h - 1, 2 * w - 1, CV_32FC2);
      m->map_half.setTo(cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
      for (int j = 0; j < 2 * h - 1; ++j) {
        auto* row = m->map_half.ptr<cv::Vec2f>(j);
        for (int i = 0; i < 2 * w - 1; ++i) {
          core::Vec2 x;
          if (i % 2 == 0 && j % 2 == 0) {
            const size_t e = static_cast<size_t>(j / 2) * w + i / 2;
            if (!ok[e]) continue;
            x = xn[e];
          } else if (!cam.undistort(core::Vec2(0.5 * i, 0.5 * j), &x) || !x.allFinite()) {
            continue;
          }
          row[i] = cv::Vec2f(static_cast<float>(2.0 * (m->F[0] * x.x() + m->F[2])),
                             static_cast<float>(2.0 * (m->F[1] * x.y() + m->F[3])));
        }
      }
    }
  }
  // The taps of both maps, which render() computed per pixel per render before 2026-12-24
  // (evening).
  auto taps = [](const cv::Mat& map, int w, int h, std::vector<Tap>* out) {
    out->assign(map.total(), Tap{});
    for (int y = 0; y < map.rows; ++y) {
      const auto* mp = map.ptr<cv::Vec2f>(y);
      for (int x = 0; x < map.cols; ++x)
        if (const Bilinear t = bilinearTaps(mp[x], w, h); t.valid) {
          Tap& o = (*out)[static_cast<size_t>(y) * map.cols + x];
          o.index = t.y0 * w + t.x0;
          o.a = static_cast<float>(t.a);
          o.b = static_cast<float>(t.b);
        }
    }
  };
  if (m->width > 0) {
    taps(m->map, m->width, m->height, &m->taps);
    if (!m->map_half.empty()) taps(m->map_half, 2 * m->width - 1, 2 * m->height - 1, &m->taps_half);
    m->depth_taps.assign(m->taps.size(), UndistortMap::DepthTap{});
    for (int y = 0; y < h; ++y) {
      const auto* mp = m->map.ptr<cv::Vec2f>(y);
      for (int x = 0; x < w; ++x) {
        const size_t i = static_cast<size_t>(y) * w + x;
        const Tap& t = m->taps[i];
        if (t.index < 0) continue;
        const int x0 = t.index % m->width, y0 = t.index / m->width;
        UndistortMap::DepthTap& d = m->depth_taps[i];
        d.nearest = (y0 + (t.b >= 0.5f ? 1 : 0)) * m->width + x0 + (t.a >= 0.5f ? 1 : 0);
        d.xn = (mp[x][0] - m->F[2]) / m->F[0];
        d.yn = (mp[x][1] - m->F[3]) / m->F[1];
      }
    }
  }
  return *(maps_[key] = std::move(m));
}

Renderer::Drawn Renderer::draw(const core::Pose& T_CtoW, const core::CameraModel& cam) {
  if (const std::string e = cam.validate(); !e.empty())
    throw std::invalid_argument("Renderer: camera " + e);
  // Radtan with all-zero coefficients is the plain pinhole: render it directly, no resampling.
  // (Equidistant with zero coefficients is the ideal fisheye r = f theta, not a pinhole.)
  if (cam.model() == core::DistortionModel::kRadTan && cam.distortion().isZero(0.0))
    return drawPinhole(T_CtoW, cam.width(), cam.height(), cam.intrinsics());

  const UndistortMap& m = undistortMap(cam);
  Drawn d;
  d.data_ = std::make_unique<Drawn::Data>();
  d.data_->renderer = this;
  d.data_->map = &m;
  d.data_->width = cam.width();
  d.data_->height = cam.height();
  if (m.width == 0) {
    d.data_->no_surface_rays = true;
    return d;
  }
  d.data_->samples = renderSamples(T_CtoW, m.width, m.height, m.F, !m.map_half.empty());
  return d;
}

RenderResult Renderer::render(const core::Pose& T_CtoW, const core::CameraModel& cam) {
  return finish(draw(T_CtoW, cam));
}

RenderResult Renderer::finish(Drawn drawn) const {
  if (!drawn.data_) throw std::invalid_argument("Renderer::finish: nothing drawn");
  Drawn::Data& dd = *drawn.data_;
  Samples& v = dd.samples;
  if (dd.renderer != this)
    throw std::invalid_argument("Renderer::finish: drawn by another renderer");
  boxes(v.k, &v.fine, v.width, v.height, v.want_half, &v.intensity, &v.half);
  if (!dd.map && !dd.no_surface_rays) return {v.intensity, v.depth, v.half};

  RenderResult out;
  out.intensity = cv::Mat(dd.height, dd.width, CV_32FC1, cv::Scalar(0.0f));
  out.depth = cv::Mat(dd.height, dd.width, CV_32FC1, cv::Scalar(kInf));
  if (dd.no_surface_rays) return out;
  const UndistortMap& m = *dd.map;
  const bool fine = !m.map_half.empty();  // fine_resampling with an even k
  // Intensity: bilinear, in double precision (cv::remap quantises positions to 1/32 px). With
  // fine resampling from the virtual image's half-pixel grid (map_half: twice the virtual
  // position), a pixel-sized footprint blurred by half a pixel's bilinear resampling instead of
  // a whole pixel's; with half_pixel_intensity the half pixels between the output pixels too.
  if (fine && options_.half_pixel_intensity) {
    out.intensity_half = cv::Mat(2 * dd.height - 1, 2 * dd.width - 1, CV_32FC1, cv::Scalar(0.0f));
    const Tap* tp = m.taps_half.data();
    float* oi = out.intensity_half.ptr<float>();
    bilinearSamples(v.half, tp, out.intensity_half.total(), oi);
    evenPositions(out.intensity_half, &out.intensity);
  }
  // Depth: plane of the nearest virtual pixel evaluated on this pixel's own ray (xn, 1), which
  // the map encodes as xn = (p - c_v) / f_v.
  const cv::Vec4f* plane = v.plane.ptr<cv::Vec4f>();
  const float* depth = v.depth.ptr<float>();
  const bool resample = !fine || out.intensity_half.empty();
  for (int y = 0; y < dd.height; ++y) {
    const Tap* tp = m.taps.data() + static_cast<size_t>(y) * dd.width;
    const Tap* tp_half =
        fine ? m.taps_half.data() + static_cast<size_t>(2 * y) * (2 * dd.width - 1) : nullptr;
    const UndistortMap::DepthTap* dt = m.depth_taps.data() + static_cast<size_t>(y) * dd.width;
    float* oi = out.intensity.ptr<float>(y);
    float* oz = out.depth.ptr<float>(y);
    if (resample)
      for (int x = 0; x < dd.width; ++x) {
        if (tp[x].index < 0) continue;
        if (!fine)
          oi[x] = bilinearSample(v.intensity, tp[x]);
        else if (tp_half[2 * x].index >= 0)
          oi[x] = bilinearSample(v.half, tp_half[2 * x]);
      }
    for (int x = 0; x < dd.width; ++x) {
      const UndistortMap::DepthTap& d = dt[x];
      if (d.nearest >= 0) oz[x] = planeDepth(plane[d.nearest], depth[d.nearest], d.xn, d.yn);
    }
  }
  return out;
}

}  // namespace esvio::render
