#include "simulator/render/renderer.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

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
    throw std::runtime_error(std::string("Renderer: OpenGL error 0x") + std::to_string(e) +
                             " in " + where);
}

}  // namespace

std::string RendererOptions::validate() const {
  if (supersampling < 1 || supersampling > 8) return "supersampling: must be in [1, 8]";
  if (!(near_m > 0.0)) return "near_m: must be > 0";
  if (max_virtual_size < 64) return "max_virtual_size: must be >= 64";
  if (!(max_anisotropy >= 1.0)) return "max_anisotropy: must be >= 1";
  return {};
}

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
  GLuint program = 0;
  GLint u_M_to_C = -1, u_N_to_C = -1, u_proj = -1, u_tex = -1, u_has_tex = -1, u_kd = -1,
        u_to_light_C = -1, u_ambient = -1, u_directional = -1;
  std::vector<Part> parts;
  std::vector<Eigen::Matrix4d> M_to_W;  ///< per object, scale included
  std::vector<GLuint> textures;
  GLuint fbo = 0, rb_intensity = 0, rb_depth_out = 0, rb_plane = 0, rb_zbuffer = 0;
  int fbo_w = 0, fbo_h = 0;
  int max_size = 0;
  bool reverse_z = false;
  PFNGLCLIPCONTROLPROC clip_control = nullptr;  ///< not exported by libOSMesa: looked up
  Lighting lighting;
  float background = 0.0f;

  void ensureFramebuffer(int w, int h) {
    if (w == fbo_w && h == fbo_h) return;
    if (w > max_size || h > max_size)
      throw std::runtime_error("Renderer: framebuffer " + std::to_string(w) + "x" +
                               std::to_string(h) + " exceeds GL limit " + std::to_string(max_size));
    if (!fbo) {
      glGenFramebuffers(1, &fbo);
      glGenRenderbuffers(1, &rb_intensity);
      glGenRenderbuffers(1, &rb_depth_out);
      glGenRenderbuffers(1, &rb_plane);
      glGenRenderbuffers(1, &rb_zbuffer);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glBindRenderbuffer(GL_RENDERBUFFER, rb_intensity);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_R32F, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, rb_depth_out);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_R32F, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, rb_plane);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, rb_zbuffer);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_intensity);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, rb_depth_out);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_RENDERBUFFER, rb_plane);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_zbuffer);
    const GLenum bufs[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
    glDrawBuffers(3, bufs);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("Renderer: incomplete framebuffer");
    checkGl("ensureFramebuffer");
    fbo_w = w;
    fbo_h = h;
  }
};

struct Renderer::UndistortMap {
  int width = 0, height = 0;  ///< of the undistorted (virtual pinhole) image
  core::Vec4 F = core::Vec4::Zero();
  cv::Mat map;                ///< CV_32FC2 per output pixel: position in the virtual image, NaN = none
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

  const GLuint vs = compile(GL_VERTEX_SHADER, shaders::kVertexShader);
  const GLuint gs = compile(GL_GEOMETRY_SHADER, shaders::kGeometryShader);
  const GLuint fs = compile(GL_FRAGMENT_SHADER, shaders::kFragmentShader);
  g.program = glCreateProgram();
  glAttachShader(g.program, vs);
  glAttachShader(g.program, gs);
  glAttachShader(g.program, fs);
  glLinkProgram(g.program);
  glDeleteShader(vs);
  glDeleteShader(gs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(g.program, GL_LINK_STATUS, &ok);
  if (!ok) throw std::runtime_error("Renderer: shader program link failed");
  g.u_M_to_C = glGetUniformLocation(g.program, "u_M_to_C");
  g.u_N_to_C = glGetUniformLocation(g.program, "u_N_to_C");
  g.u_proj = glGetUniformLocation(g.program, "u_proj");
  g.u_tex = glGetUniformLocation(g.program, "u_tex");
  g.u_has_tex = glGetUniformLocation(g.program, "u_has_tex");
  g.u_kd = glGetUniformLocation(g.program, "u_kd");
  g.u_to_light_C = glGetUniformLocation(g.program, "u_to_light_C");
  g.u_ambient = glGetUniformLocation(g.program, "u_ambient");
  g.u_directional = glGetUniformLocation(g.program, "u_directional");

  // Textures: sRGB storage so that sampling and mipmapping happen on linear values.
  const bool aniso = context_->hasExtension("GL_EXT_texture_filter_anisotropic") ||
                     context_->hasExtension("GL_ARB_texture_filter_anisotropic");
  float max_aniso = 1.0f;
  if (aniso) glGetFloatv(GL_MAX_TEXTURE_MAX_ANISOTROPY_EXT, &max_aniso);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (size_t i = 0; i < scene.textures.size(); ++i) {
    cv::Mat img = scene.textures.image(static_cast<int>(i));
    if (!img.isContinuous()) img = img.clone();
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_SRGB8, img.cols, img.rows, 0, GL_RGB, GL_UNSIGNED_BYTE,
                 img.data);
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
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
      if (mat.texture >= 0 && !p.uvs.empty()) part.texture = g.textures.at(static_cast<size_t>(mat.texture));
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
  if (!g.textures.empty()) glDeleteTextures(static_cast<GLsizei>(g.textures.size()), g.textures.data());
  if (g.fbo) {
    glDeleteFramebuffers(1, &g.fbo);
    glDeleteRenderbuffers(1, &g.rb_intensity);
    glDeleteRenderbuffers(1, &g.rb_depth_out);
    glDeleteRenderbuffers(1, &g.rb_plane);
    glDeleteRenderbuffers(1, &g.rb_zbuffer);
  }
  glDeleteProgram(g.program);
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
  if (!(std::abs(den) > 1e-6) || !(z > 0.0) || std::abs(z - z_sample) > 0.5 * z_sample) return z_sample;
  return static_cast<float>(z);
}

}  // namespace

struct Renderer::Samples {
  cv::Mat intensity;  ///< CV_32FC1
  cv::Mat depth;      ///< CV_32FC1, +inf = none
  cv::Mat plane;      ///< CV_32FC4 (n, d) of the representative sample
};

Renderer::Samples Renderer::renderSamples(const core::Pose& T_CtoW, int width, int height,
                                          const core::Vec4& F) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("Renderer: image size must be > 0");
  if (!(F.allFinite() && F[0] > 0.0 && F[1] > 0.0))
    throw std::invalid_argument("Renderer: intrinsics must be finite with fx, fy > 0");
  const int k = options_.supersampling;
  const int W = width * k, H = height * k;
  // A k-times finer grid over the same image area: output pixel u spans [u - 0.5, u + 0.5], so
  // fine pixel i has its centre at u = (i + 0.5) / k - 0.5, i.e. u_fine = k (u + 0.5) - 0.5.
  const core::Vec4 Fk(k * F[0], k * F[1], k * (F[2] + 0.5) - 0.5, k * (F[3] + 0.5) - 0.5);

  context_->makeCurrent();
  Gpu& g = *gpu_;
  g.ensureFramebuffer(W, H);
  glBindFramebuffer(GL_FRAMEBUFFER, g.fbo);
  glViewport(0, 0, W, H);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glEnable(GL_DEPTH_TEST);
  if (g.reverse_z) {
    g.clip_control(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glDepthFunc(GL_GREATER);
  } else {
    glDepthFunc(GL_LESS);
  }
  const float clear_i[4] = {g.background, 0, 0, 0};
  const float clear_0[4] = {0, 0, 0, 0};  // depth 0 = no surface, turned into +inf below
  glClearBufferfv(GL_COLOR, 0, clear_i);
  glClearBufferfv(GL_COLOR, 1, clear_0);
  glClearBufferfv(GL_COLOR, 2, clear_0);
  const float clear_depth = g.reverse_z ? 0.0f : 1.0f;
  glClearBufferfv(GL_DEPTH, 0, &clear_depth);

  glUseProgram(g.program);
  const Eigen::Matrix4d P_d = projection(W, H, Fk, options_.near_m, g.reverse_z);
  const Eigen::Matrix4f P = P_d.cast<float>();
  // The four side planes of the view pyramid in the camera frame (Gribb & Hartmann: clip-space
  // -w <= x, y <= w is row3 +- row0, row3 +- row1 of P), normalised so that a . [c; 1] is a
  // distance. Their intersection lies in front of the camera; near and far are left to GL (a
  // part beyond them is drawn and clipped: conservative).
  Eigen::Matrix<double, 4, 4> planes;
  planes.row(0) = P_d.row(3) + P_d.row(0);
  planes.row(1) = P_d.row(3) - P_d.row(0);
  planes.row(2) = P_d.row(3) + P_d.row(1);
  planes.row(3) = P_d.row(3) - P_d.row(1);
  for (int i = 0; i < 4; ++i) planes.row(i) /= planes.row(i).head<3>().norm();
  stats_ = RenderStats{};
  glUniformMatrix4fv(g.u_proj, 1, GL_FALSE, P.data());  // Eigen is column-major like GL
  const core::Pose T_WtoC = T_CtoW.inverse();
  const Eigen::Vector3f to_light_C = (T_WtoC.R() * -g.lighting.direction_inW).cast<float>();
  glUniform3fv(g.u_to_light_C, 1, to_light_C.data());
  glUniform1f(g.u_ambient, static_cast<float>(g.lighting.ambient));
  glUniform1f(g.u_directional, static_cast<float>(g.lighting.directional));
  glUniform1i(g.u_tex, 0);
  glActiveTexture(GL_TEXTURE0);
  const Eigen::Matrix4d T_WtoC_m = T_WtoC.matrix();
  size_t last_object = static_cast<size_t>(-1), last_tested = static_cast<size_t>(-1);
  Eigen::Matrix4d M_to_C = Eigen::Matrix4d::Identity();
  double scale_C = 1.0;
  for (const Gpu::Part& p : g.parts) {
    if (options_.frustum_culling) {
      if (p.object != last_tested) {
        M_to_C = T_WtoC_m * g.M_to_W[p.object];
        scale_C = M_to_C.topLeftCorner<3, 3>().colwise().norm().maxCoeff();  // R diag(s): max s
        last_tested = p.object;
      }
      const Eigen::Vector4d c_C = M_to_C * p.centre_M.homogeneous();
      const double r = p.radius_M * scale_C;
      if (((planes * c_C).array() < -r).any()) {
        ++stats_.parts_culled;
        continue;
      }
    }
    ++stats_.parts_drawn;
    stats_.triangles_drawn += static_cast<std::size_t>(p.count / 3);
    if (p.object != last_object) {
      M_to_C = T_WtoC_m * g.M_to_W[p.object];
      const Eigen::Matrix3f N_to_C =
          M_to_C.topLeftCorner<3, 3>().inverse().transpose().cast<float>();
      const Eigen::Matrix4f M_to_C_f = M_to_C.cast<float>();
      glUniformMatrix4fv(g.u_M_to_C, 1, GL_FALSE, M_to_C_f.data());
      glUniformMatrix3fv(g.u_N_to_C, 1, GL_FALSE, N_to_C.data());
      last_object = p.object;
    }
    glUniform3fv(g.u_kd, 1, p.kd.data());
    glUniform1i(g.u_has_tex, p.texture ? 1 : 0);
    glBindTexture(GL_TEXTURE_2D, p.texture);
    glBindVertexArray(p.vao);
    glDrawElements(GL_TRIANGLES, p.count, GL_UNSIGNED_INT, nullptr);
  }
  glBindVertexArray(0);

  Samples fine;
  fine.intensity.create(H, W, CV_32FC1);
  fine.depth.create(H, W, CV_32FC1);
  fine.plane.create(H, W, CV_32FC4);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, W, H, GL_RED, GL_FLOAT, fine.intensity.data);
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, W, H, GL_RED, GL_FLOAT, fine.depth.data);
  glReadBuffer(GL_COLOR_ATTACHMENT2);
  glReadPixels(0, 0, W, H, GL_RGBA, GL_FLOAT, fine.plane.data);
  checkGl("render");
  fine.depth.setTo(kInf, fine.depth <= 0.0f);
  if (k == 1) return fine;

  // k x k box average of intensity; depth from the plane of the representative sample, evaluated
  // on the ray of the output pixel centre.
  Samples out;
  out.intensity.create(height, width, CV_32FC1);
  out.depth.create(height, width, CV_32FC1);
  out.plane.create(height, width, CV_32FC4);
  const double inv_n = 1.0 / (k * k);
  for (int y = 0; y < height; ++y) {
    const double yn = (y - F[3]) / F[1];
    for (int x = 0; x < width; ++x) {
      double sum = 0.0;
      for (int dy = 0; dy < k; ++dy) {
        const float* pi = fine.intensity.ptr<float>(y * k + dy) + x * k;
        for (int dx = 0; dx < k; ++dx) sum += pi[dx];
      }
      out.intensity.at<float>(y, x) = static_cast<float>(sum * inv_n);
      const int ry = y * k + k / 2, rx = x * k + k / 2;
      const cv::Vec4f& pl = fine.plane.at<cv::Vec4f>(ry, rx);
      out.plane.at<cv::Vec4f>(y, x) = pl;
      out.depth.at<float>(y, x) = planeDepth(pl, fine.depth.at<float>(ry, rx), (x - F[2]) / F[0], yn);
    }
  }
  return out;
}

RenderResult Renderer::renderPinhole(const core::Pose& T_CtoW, int width, int height,
                                     const core::Vec4& F) {
  Samples s = renderSamples(T_CtoW, width, height, F);
  return {s.intensity, s.depth};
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
  }
  return *(maps_[key] = std::move(m));
}

RenderResult Renderer::render(const core::Pose& T_CtoW, const core::CameraModel& cam) {
  if (const std::string e = cam.validate(); !e.empty())
    throw std::invalid_argument("Renderer: camera " + e);
  // Radtan with all-zero coefficients is the plain pinhole: render it directly, no resampling.
  // (Equidistant with zero coefficients is the ideal fisheye r = f theta, not a pinhole.)
  if (cam.model() == core::DistortionModel::kRadTan && cam.distortion().isZero(0.0))
    return renderPinhole(T_CtoW, cam.width(), cam.height(), cam.intrinsics());

  const UndistortMap& m = undistortMap(cam);
  RenderResult out;
  out.intensity = cv::Mat(cam.height(), cam.width(), CV_32FC1, cv::Scalar(0.0f));
  out.depth = cv::Mat(cam.height(), cam.width(), CV_32FC1, cv::Scalar(kInf));
  if (m.width == 0) return out;
  const Samples v = renderSamples(T_CtoW, m.width, m.height, m.F);
  // Intensity: bilinear, in double precision (cv::remap quantises positions to 1/32 px). Depth:
  // plane of the nearest virtual pixel evaluated on this pixel's own ray (xn, 1), which the map
  // encodes as xn = (p - c_v) / f_v.
  for (int y = 0; y < cam.height(); ++y) {
    const auto* mp = m.map.ptr<cv::Vec2f>(y);
    float* oi = out.intensity.ptr<float>(y);
    float* oz = out.depth.ptr<float>(y);
    for (int x = 0; x < cam.width(); ++x) {
      const double px = mp[x][0], py = mp[x][1];
      if (!(std::isfinite(px) && std::isfinite(py))) continue;
      const int x0 = std::clamp(static_cast<int>(std::floor(px)), 0, m.width - 2);
      const int y0 = std::clamp(static_cast<int>(std::floor(py)), 0, m.height - 2);
      const double a = std::clamp(px - x0, 0.0, 1.0), b = std::clamp(py - y0, 0.0, 1.0);
      const float* i0 = v.intensity.ptr<float>(y0);
      const float* i1 = v.intensity.ptr<float>(y0 + 1);
      oi[x] = static_cast<float>((1 - a) * (1 - b) * i0[x0] + a * (1 - b) * i0[x0 + 1] +
                                 (1 - a) * b * i1[x0] + a * b * i1[x0 + 1]);
      const int nx = x0 + (a >= 0.5 ? 1 : 0), ny = y0 + (b >= 0.5 ? 1 : 0);
      oz[x] = planeDepth(v.plane.at<cv::Vec4f>(ny, nx), v.depth.at<float>(ny, nx),
                         (px - m.F[2]) / m.F[0], (py - m.F[3]) / m.F[1]);
    }
  }
  return out;
}

}  // namespace esvio::render
