// knn_relabel: one pass of the KNN relabel on a frontier (cpu_reference/knn_relabel.h): an
// unlabelled vertex takes the majority label of its labelled neighbours once at least
// min(k, degree) of them are labelled (tie: lowest label). A pass looks only at its worklist
// (the first: every unlabelled vertex; then the unlabelled neighbours of the vertices the pass
// before labelled), as ref::knn_relabel does, in three dispatches so that every decision reads
// the labels from before the pass (Jacobi):
//   MODE 0 decide: decided[i] = the new label of work_in[i] from `labels`, or -1; counters[1]
//                  counts the labelled ones.
//   MODE 1 apply:  labels[work_in[i]] = decided[i] where >= 0.
//   MODE 2 push:   each still-unlabelled neighbour u of a vertex labelled this pass joins
//                  work_out once (stamp[u] = pass, taken with atomicExchange); counters[0]
//                  counts work_out.
// Integer only, so the labels agree exactly with the CPU; the order of work_out depends on the
// scheduling, which no decision reads.
#version 450

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int MODE = 0;

layout(std430, set = 0, binding = 0) readonly buffer Offsets { int offsets[]; };     // #V+1
layout(std430, set = 0, binding = 1) readonly buffer Neighbors { int neighbors[]; }; // offsets[#V]
layout(std430, set = 0, binding = 2) buffer Labels { int labels[]; };                // #V
layout(std430, set = 0, binding = 3) readonly buffer WorkIn { int work_in[]; };      // count
layout(std430, set = 0, binding = 4) writeonly buffer WorkOut { int work_out[]; };   // <= #V
layout(std430, set = 0, binding = 5) buffer Decided { int decided[]; };              // count
layout(std430, set = 0, binding = 6) buffer Stamp { int stamp[]; };                  // #V
layout(std430, set = 0, binding = 7) buffer Counters { uint counters[]; };           // 2

layout(push_constant) uniform Push {
  uint count;  // entries of work_in
  int k;
  int pass;    // 1, 2, ... (the stamp of this pass)
} pc;

int relabel_one(int v) {
  int begin = offsets[v], end = offsets[v + 1];
  int degree = end - begin;
  if (degree == 0) return -1;
  int labelled = 0;
  for (int e = begin; e < end; ++e) labelled += labels[neighbors[e]] >= 0 ? 1 : 0;
  if (labelled < min(pc.k, degree)) return -1;
  int best = -1, best_count = 0;
  for (int e = begin; e < end; ++e) {
    int l = labels[neighbors[e]];
    if (l < 0) continue;
    int count = 0;
    for (int f = begin; f < end; ++f) count += labels[neighbors[f]] == l ? 1 : 0;
    if (count > best_count || (count == best_count && l < best)) {
      best = l;
      best_count = count;
    }
  }
  return best;
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  int v = work_in[i];
  if (MODE == 0) {
    int l = labels[v] >= 0 ? -1 : relabel_one(v);
    decided[i] = l;
    if (l >= 0) atomicAdd(counters[1], 1u);
  } else if (MODE == 1) {
    if (decided[i] >= 0) labels[v] = decided[i];
  } else {
    if (decided[i] < 0) return;
    for (int e = offsets[v]; e < offsets[v + 1]; ++e) {
      int u = neighbors[e];
      if (labels[u] >= 0) continue;
      if (atomicExchange(stamp[u], pc.pass) == pc.pass) continue;
      work_out[atomicAdd(counters[0], 1u)] = u;
    }
  }
}
