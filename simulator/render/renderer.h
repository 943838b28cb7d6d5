#pragma once
// Renders a Scene for a core::CameraModel: linear grey intensity and depth along the optical axis.
//
// Geometry. The projection matrix is built from (fx, fy, cx, cy) so that the camera-frame point
// (X, Y, Z) (OpenCV axes: x right, y down, z forward) lands at pixel (fx X/Z + cx, fy Y/Z + cy)
// with pixel centres at integer coordinates and (0, 0) the centre of the top-left pixel, exactly
// as core::CameraModel::project. Lens distortion is rendered by drawing an undistorted pinhole
// image that covers the whole distorted field of view and resampling each output pixel at
// undistort(u, v) (map precomputed per camera; bilinear, from the virtual image's half-pixel grid
// at an even supersampling: RendererOptions::fine_resampling).
//
// Depth is the camera-frame Z of the visible surface, never recovered from the depth buffer (which
// only resolves visibility: reversed floating-point, infinite far plane via glClipControl). The
// shaders write, per sample, the eye-space z (perspective-correct interpolation is exact for the
// affine function z over a triangle) and the plane n . X = d of the sample's triangle (a geometry
// shader computes it from the three camera-frame vertices). Wherever an output pixel's ray r is
// not exactly a sample's ray (supersampling, distortion resampling) its depth is d / (n . r) with
// the plane of one representative sample: exact for planar surfaces and never a blend of two
// surfaces at depth edges.
//
// Anti-aliasing: supersampling by an integer factor k (render at k x resolution, k x k box
// average of intensity). Depth and plane are those of the surface at the output pixel centre,
// from a second pass at output resolution (RendererOptions::separate_depth_pass).
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <tuple>

#include "estimator/core/camera.h"
#include "estimator/core/pose.h"
#include "simulator/render/gl_context.h"
#include "simulator/render/scene.h"

namespace esvio::render {

struct RendererOptions {
  int supersampling = 2;        ///< k: render k x k samples per output pixel (1 = off)
  double near_m = 0.01;         ///< near clipping distance [m]; there is no far plane
  int max_virtual_size = 4096;  ///< cap on the undistorted image side [px]; beyond, its focal
                                ///< length shrinks so that it still covers the field of view
  /// Anisotropic texture filtering (used when the driver offers it). Off by default: on llvmpipe
  /// it costs ~10x per frame in grazing views (the street's road), and supersampling already
  /// anti-aliases; trilinear mipmapping is always on.
  double max_anisotropy = 1.0;
  /// Image-space footprint [output px] that texture filtering is chosen for: the mip level is
  /// raised (GL_TEXTURE_LOD_BIAS = max(0, log2(k texture_footprint_px)) at supersampling k) so
  /// that a texture is filtered for this footprint or for one supersample, whichever is larger.
  /// Then supersampling refines geometric edges and no longer changes how much texture detail an
  /// output pixel sees: the images converge in k (the dense reference, k = 4, against k = 8 on a
  /// 120 x 90 rpg rig in the desk, seed 4, footprint 0.5: events +1.2 % instead of -2.6 %, median
  /// timestamp difference 0.11 instead of 0.22 ms; simulator/README.md, "Images that converge in
  /// the supersampling").
  /// Default 0.75 (since later on 2026-12-25; 0.5 before): at supersampling 2 the bias is then
  /// log2(1.5) = 0.58 levels, so the supersamples no longer read textures at their own Nyquist
  /// rate, where trilinear filtering aliases and a render stops being a warp of its neighbour.
  /// That lets the motion-compensated events take renders 20 ms apart on slow motions
  /// (SimulationOptions::warpMinRateHz; chosen on the desk / rpg seed 1, the smallest footprint
  /// of 0.5 / 0.75 / 1.0 whose median timestamp error stays within 0.2 ms at a 50 Hz floor:
  /// 0.205 / 0.168 / 0.148 ms). It costs texture detail: against 0.5 px, 4-5 % (camera 0) and
  /// 4 % (camera 1) fewer events on the desk, 12-13 % on the office (VGA), at supersampling 2
  /// and 4 alike. At k = 1 the bias is 0 (log2(0.75) < 0): those images are unchanged.
  /// 0 = each supersample's own spacing (the only rule before 2026-12-25).
  double texture_footprint_px = 0.75;
  /// Skip the mesh parts whose bounding sphere lies outside the view pyramid. The image does not
  /// change (a part outside the pyramid has no fragment in it; tested bit for bit); scenes of
  /// many small meshes render faster (bench_render, BM_RenderManyMeshes).
  bool frustum_culling = true;
  /// The order in which the visible mesh parts are drawn in each pass:
  ///   kAsLoaded: the scene file's order (the only order before 2026-12-25);
  ///   kFrontToBack (default): parts whose bounding sphere does not contain the camera first,
  ///     nearest centre first, then the parts that enclose the camera (a room's shell: the
  ///     background) in the scene's order. llvmpipe tests depth before shading, so a fragment
  ///     hidden by a part drawn earlier is never shaded; scenes list their room first, i.e. back to
  ///     front. Only exact depth ties between parts can resolve differently (the first drawn
  ///     wins): on the bundled scenes' views, 3 pixels of one view differ (RenderOrder test).
  enum class DrawOrder { kAsLoaded, kFrontToBack };
  DrawOrder draw_order = DrawOrder::kFrontToBack;
  /// With supersampling k > 1: depth and plane come from a second pass at output resolution, at
  /// the pixel centre, and only intensity is rendered at k x k samples (bench_render: 1.3-1.5x
  /// faster per render). false: one pass writes all three at k x k samples and the sample
  /// (k/2, k/2) gives the pixel its depth (for even k a quarter pixel off centre). That was the
  /// only path before 2026-12-23; bench_render keeps it as the baseline.
  bool separate_depth_pass = true;
  /// With an even supersampling k: also return RenderResult::intensity_half, the box average of
  /// a pixel-sized footprint at every half output pixel (what a pixel shifted by half a pixel
  /// would see), from the same k x k samples, and take the output intensity from its even
  /// positions. The motion-compensated event synthesis warps it: between renders it needs the
  /// image at sub-pixel shifts, which interpolating the output image (already box-filtered)
  /// blurs (simulator/README.md, fidelity). Ignored for odd k.
  bool half_pixel_intensity = false;
  /// Lens distortion with an even supersampling k: an output pixel is resampled (bilinear) from
  /// the virtual image's half-pixel grid (box averages of k x k samples every k/2 samples)
  /// instead of its pixel grid, so that the resampling adds half a pixel of blur, not a whole
  /// pixel's, to the pixel footprint. false = the former resampling (before 2026-12-24; 5-6 %
  /// fewer events on the desk with the rpg rig, simulator/README.md).
  bool fine_resampling = true;
  /// How textures are stored (their files are 8-bit sRGB):
  ///   kSrgb8: as sRGB8, decoded by the driver when sampled (llvmpipe approximates the curve:
  ///           up to 0.7 % off the exact decode); the only storage before 2026-12-24 (evening);
  ///   kLinearFloat: decoded on the CPU with the exact curve, linear float RGB (4x the memory;
  ///           the reference of the tests);
  ///   kLuminance (default): a texture used only by grey materials (grey diffuse colour and
  ///           vertex colours: only its luminance reaches the image) as its exactly decoded
  ///           luminance in one float channel, the image of kLinearFloat to float rounding with
  ///           25-30 % cheaper draws on llvmpipe; the others as kSrgb8.
  enum class TextureStorage { kSrgb8, kLinearFloat, kLuminance };
  TextureStorage textures = TextureStorage::kLuminance;
  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

/// "srgb8", "linear_float" or "luminance" (esvio_sim's meta.yaml: render.textures).
const char* toString(RendererOptions::TextureStorage storage);
/// "as_loaded" or "front_to_back" (meta.yaml: render.draw_order).
const char* toString(RendererOptions::DrawOrder order);

/// What the last render drew (per rendered view: a radtan camera is one pinhole view).
struct RenderStats {
  int parts_drawn = 0;
  int parts_culled = 0;
  std::size_t triangles_drawn = 0;
  int parts_moved = 0;  ///< visible parts drawn at another place than in the scene's order
};

struct RenderResult {
  cv::Mat intensity;  ///< CV_32FC1, linear, [0, 1]
  cv::Mat depth;      ///< CV_32FC1, camera-frame Z [m], +inf where no surface is hit
  /// With RendererOptions::half_pixel_intensity (and an even supersampling): CV_32FC1 of
  /// (2 height - 1) x (2 width - 1), element (j, i) the intensity a pixel centred at output
  /// coordinates (i / 2, j / 2) sees; intensity(y, x) = intensity_half(2 y, 2 x). Else empty.
  cv::Mat intensity_half;
};

class Renderer {
 public:
  /// Uploads every mesh and texture of the scene once. The scene need not outlive the renderer.
  /// Throws std::invalid_argument for bad options, std::runtime_error for GL failures.
  Renderer(std::shared_ptr<GlContext> context, const Scene& scene,
           const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders the scene seen by a camera at T_CtoW (x_W = T_CtoW * x_C). Throws
  /// std::invalid_argument when cam.validate() fails. Equal to finish(draw(T_CtoW, cam)).
  RenderResult render(const core::Pose& T_CtoW, const core::CameraModel& cam);

  /// A view drawn by the driver and read back, not yet turned into images (box averages of the
  /// supersamples, lens resampling, depth along each output ray). Move-only; finish it with the
  /// renderer that drew it, while that renderer lives (it refers to the renderer's lens maps).
  class Drawn {
   public:
    Drawn();
    ~Drawn();
    Drawn(Drawn&&) noexcept;
    Drawn& operator=(Drawn&&) noexcept;
    bool empty() const { return !data_; }

   private:
    friend class Renderer;
    struct Data;
    std::unique_ptr<Data> data_;
  };
  /// The GL half of render(), on the thread that owns the context.
  Drawn draw(const core::Pose& T_CtoW, const core::CameraModel& cam);
  /// The CPU half of render(). It touches no GL and no state of the renderer but its options and
  /// the camera's lens map (made by draw() and never changed after), so it may run on another
  /// thread while draw() makes the next view (the simulator does: sim::Simulation). The same
  /// result bit for bit, on whichever thread. Throws std::invalid_argument for an empty Drawn
  /// or one drawn by another renderer.
  RenderResult finish(Drawn drawn) const;

  /// Pinhole image of size width x height with intrinsics (fx, fy, cx, cy), no distortion.
  RenderResult renderPinhole(const core::Pose& T_CtoW, int width, int height,
                             const core::Vec4& intrinsics);

  const RendererOptions& options() const { return options_; }
  const RenderStats& lastStats() const { return stats_; }
  /// Textures stored as luminance (RendererOptions::TextureStorage::kLuminance).
  int luminanceTextureCount() const { return luminance_textures_; }

 private:
  struct Gpu;
  struct Tap;
  struct UndistortMap;
  struct Samples;
  /// want_half (even supersampling only): also the half-pixel box averages (Samples::half), and
  /// the intensity from their even positions.
  Samples renderSamples(const core::Pose& T_CtoW, int width, int height, const core::Vec4& F,
                        bool want_half);
  const UndistortMap& undistortMap(const core::CameraModel& cam);
  Drawn drawPinhole(const core::Pose& T_CtoW, int width, int height, const core::Vec4& F);

  std::shared_ptr<GlContext> context_;
  RendererOptions options_;
  std::unique_ptr<Gpu> gpu_;
  RenderStats stats_;
  int luminance_textures_ = 0;
  std::map<
      std::tuple<int, int, int, double, double, double, double, double, double, double, double>,
      std::unique_ptr<UndistortMap>>
      maps_;
};

}  // namespace esvio::render
