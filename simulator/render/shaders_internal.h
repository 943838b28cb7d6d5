#pragma once
// The renderer's GLSL programs (OpenGL 3.3 core), private to renderer.cpp: a vertex shader that
// takes model-to-camera in the camera frame, a geometry shader that gives every fragment its
// triangle's plane (exact depth at any sample, for supersampling and depth edges) and fragment
// shaders writing intensity, depth and the plane to colour attachments.
//
// Three programs are linked from them (renderer.cpp says when each is used):
//   combined: vertex + geometryShader(true) + fragmentShader(true, true): intensity, depth and
//             plane in one pass;
//   shading:  vertex (outputs renamed g_ -> v_, no geometry stage) + fragmentShader(true,
//             false): intensity only, for the supersampled pass;
//   plane:    vertex + geometryShader(false) + fragmentShader(false, true): depth and plane
//             only, for the pass at output resolution.

#include <string>

namespace esvio::render::shaders {

// All shading happens in the camera frame (OpenCV axes), so that large world coordinates (a 200 m
// street) never reach single precision: model-to-camera is composed in double on the CPU.
inline constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec3 a_col;
uniform mat4 u_M_to_C;
uniform mat3 u_N_to_C;
uniform mat4 u_proj;
out vec3 g_posC;
out vec3 g_nrmC;
out vec2 g_uv;
out vec3 g_col;
void main() {
  vec4 pC = u_M_to_C * vec4(a_pos, 1.0);
  g_posC = pC.xyz;
  g_nrmC = u_N_to_C * a_nrm;
  g_uv = a_uv;
  g_col = a_col;
  gl_Position = u_proj * pC;
}
)";

// Passes triangles through and attaches their camera-frame plane (unit n, d = n . X); with
// attributes = false only the position goes through (the plane pass needs nothing else).
inline std::string geometryShader(bool attributes) {
  const std::string attr_in =
      attributes ? "in vec3 g_nrmC[];\nin vec2 g_uv[];\nin vec3 g_col[];\n" : "";
  const std::string attr_out =
      attributes ? "out vec3 v_nrmC;\nout vec2 v_uv;\nout vec3 v_col;\n" : "";
  const std::string attr_copy =
      attributes ? "    v_nrmC = g_nrmC[i];\n    v_uv = g_uv[i];\n    v_col = g_col[i];\n" : "";
  return R"(#version 330 core
layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;
in vec3 g_posC[];
)" + attr_in +
         "out vec3 v_posC;\n" + attr_out + R"(flat out vec4 v_plane;
void main() {
  vec3 n = cross(g_posC[1] - g_posC[0], g_posC[2] - g_posC[0]);
  float len = length(n);
  vec4 plane = vec4(0.0);
  if (len > 0.0) {
    n /= len;
    plane = vec4(n, dot(n, (g_posC[0] + g_posC[1] + g_posC[2]) / 3.0));
  }
  for (int i = 0; i < 3; ++i) {
    gl_Position = gl_in[i].gl_Position;
    v_posC = g_posC[i];
)" + attr_copy +
         R"(    v_plane = plane;
    EmitVertex();
  }
  EndPrimitive();
}
)";
}

// Lambertian: albedo * (ambient + directional * max(0, n . l)), with the normal turned towards
// the camera (meshes of the wild have inconsistent winding; surfaces are lit two-sided).
// Grey = Rec. 709 luminance of linear RGB. Depth output = camera-frame z. One body for every
// program that writes intensity, so that they give the same value at the same sample.
//   intensity: location 0 o_intensity (then depth and plane follow it when both are asked);
//   depth_plane: o_depth and o_plane (locations 0 and 1 without intensity, 1 and 2 with).
inline std::string fragmentShader(bool intensity, bool depth_plane) {
  std::string s = "#version 330 core\nin vec3 v_posC;\n";
  if (intensity) s += "in vec3 v_nrmC;\nin vec2 v_uv;\nin vec3 v_col;\n";
  if (depth_plane) s += "flat in vec4 v_plane;\n";
  if (intensity)
    s += R"(uniform sampler2D u_tex;
uniform int u_has_tex;
uniform vec3 u_kd;
uniform vec3 u_to_light_C;
uniform float u_ambient;
uniform float u_directional;
layout(location = 0) out float o_intensity;
)";
  if (depth_plane) {
    const int at = intensity ? 1 : 0;
    s += "layout(location = " + std::to_string(at) + ") out float o_depth;\n";
    s += "layout(location = " + std::to_string(at + 1) + ") out vec4 o_plane;\n";
  }
  s += "void main() {\n";
  if (intensity)
    s += R"(  vec3 albedo = u_kd * v_col;
  if (u_has_tex != 0) albedo *= texture(u_tex, v_uv).rgb;
  vec3 n = v_nrmC;
  if (dot(n, n) < 1e-12) n = cross(dFdx(v_posC), dFdy(v_posC));
  n = normalize(n);
  if (dot(n, -v_posC) < 0.0) n = -n;
  float shade = u_ambient + u_directional * max(dot(n, u_to_light_C), 0.0);
  o_intensity = clamp(dot(albedo * shade, vec3(0.2126, 0.7152, 0.0722)), 0.0, 1.0);
)";
  if (depth_plane) s += "  o_depth = v_posC.z;\n  o_plane = v_plane;\n";
  return s + "}\n";
}

}  // namespace esvio::render::shaders
