#version 450
// Fragment stage of the offscreen renderer: two-sided Lambert with a little ambient, plus the
// geometry targets (triangle id, barycentrics, depth) that lift a pixel onto the surface.

layout(set = 0, binding = 0) uniform sampler2D albedo_texture;  // 1x1 white when untextured

layout(location = 0) in vec3 v_normal;
layout(location = 1) in vec2 v_uv;
layout(location = 2) in vec3 v_albedo;
layout(location = 3) in float v_depth;
layout(location = 4) in vec2 v_bary;
layout(location = 5) flat in int v_triangle;

layout(location = 0) out vec4 out_color;
layout(location = 1) out int out_triangle;
layout(location = 2) out vec2 out_bary;
layout(location = 3) out float out_depth;

// Light direction in camera space (towards the light): above, to the right and in front, like a
// key light by the camera. Fixed so that renders are comparable between meshes and runs.
const vec3 kLight = vec3(0.25, 0.35, 1.0);
const float kAmbient = 0.25;

void main() {
  // |n.l|: meshes with inconsistent winding and open inner parts still shade as lit surfaces.
  // A zero normal (a vertex of only degenerate triangles) is shaded as fully lit, not NaN.
  float len = length(v_normal);
  float lambert = len > 0.0 ? abs(dot(v_normal / len, normalize(kLight))) : 1.0;
  // Image rows are stored top first, so texture row 0 is v = 1 (the OBJ convention).
  vec3 tex = texture(albedo_texture, vec2(v_uv.x, 1.0 - v_uv.y)).rgb;
  vec3 albedo = v_albedo * tex;
  out_color = vec4(albedo * (kAmbient + (1.0 - kAmbient) * lambert), 1.0);
  out_triangle = v_triangle;
  out_bary = v_bary;
  out_depth = v_depth;
}
