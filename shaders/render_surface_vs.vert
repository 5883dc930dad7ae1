#version 450
// Vertex stage of the offscreen renderer (host/render/renderer.cpp). One vertex per triangle
// corner (non-indexed draw from vertex 0), so gl_VertexIndex / 3 is the triangle id and
// gl_VertexIndex % 3 the corner: the corner's barycentric coordinates interpolate (perspective-
// correctly) to the exact surface point of every covered pixel.

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec3 in_albedo;

layout(push_constant) uniform Push {
  mat4 clip_from_model;
  mat4 camera_from_model;  // rigid, so its 3x3 part also turns normals
} pc;

layout(location = 0) out vec3 v_normal;     // camera space
layout(location = 1) out vec2 v_uv;
layout(location = 2) out vec3 v_albedo;
layout(location = 3) out float v_depth;     // distance along the view axis (camera -z)
layout(location = 4) out vec2 v_bary;       // (b1, b2); b0 = 1 - b1 - b2
layout(location = 5) flat out int v_triangle;

void main() {
  int corner = gl_VertexIndex % 3;
  v_triangle = gl_VertexIndex / 3;
  v_bary = vec2(corner == 1 ? 1.0 : 0.0, corner == 2 ? 1.0 : 0.0);
  v_normal = mat3(pc.camera_from_model) * in_normal;
  v_uv = in_uv;
  v_albedo = in_albedo;
  v_depth = -(pc.camera_from_model * vec4(in_position, 1.0)).z;
  gl_Position = pc.clip_from_model * vec4(in_position, 1.0);
}
