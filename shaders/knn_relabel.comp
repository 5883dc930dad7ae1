// knn_relabel: one Jacobi pass of the KNN relabel (cpu_reference/knn_relabel.h,
// knn_relabel_pass): an unlabelled vertex takes the majority label of its labelled neighbours
// once at least min(k, degree) of them are labelled (tie: lowest label). Integer only; the count
// of vertices labelled is added to `changed` with an integer atomic (no float atomics needed).
#version 450

layout(local_size_x_id = 0) in;

layout(std430, set = 0, binding = 0) readonly buffer Offsets { int offsets[]; };     // #V+1
layout(std430, set = 0, binding = 1) readonly buffer Neighbors { int neighbors[]; }; // offsets[#V]
layout(std430, set = 0, binding = 2) readonly buffer LabelsIn { int labels_in[]; };  // #V
layout(std430, set = 0, binding = 3) writeonly buffer LabelsOut { int labels_out[]; };  // #V
layout(std430, set = 0, binding = 4) buffer Changed { uint changed; };

layout(push_constant) uniform Push {
  uint num_vertices;
  int k;
} pc;

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.num_vertices) return;
  int own = labels_in[v];
  if (own >= 0) {
    labels_out[v] = own;
    return;
  }
  int begin = offsets[v], end = offsets[v + 1];
  int degree = end - begin;
  int labelled = 0;
  for (int e = begin; e < end; ++e) labelled += labels_in[neighbors[e]] >= 0 ? 1 : 0;
  if (degree == 0 || labelled < min(pc.k, degree)) {
    labels_out[v] = -1;
    return;
  }
  int best = -1, best_count = 0;
  for (int e = begin; e < end; ++e) {
    int l = labels_in[neighbors[e]];
    if (l < 0) continue;
    int count = 0;
    for (int f = begin; f < end; ++f) count += labels_in[neighbors[f]] == l ? 1 : 0;
    if (count > best_count || (count == best_count && l < best)) {
      best = l;
      best_count = count;
    }
  }
  labels_out[v] = best;
  atomicAdd(changed, 1u);
}
