// Test kernel for the compute core: y[i] = a * x[i] + y[i] + bias, with `a` a push constant and
// `bias` a specialization constant, so one dispatch exercises buffers, push and spec constants.
#version 450
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const int bias = 0;
layout(std430, set = 0, binding = 0) readonly buffer X { float x[]; };
layout(std430, set = 0, binding = 1) buffer Y { float y[]; };
layout(push_constant) uniform Push { float a; uint n; } pc;
void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.n) return;
  y[i] = pc.a * x[i] + y[i] + float(bias);
}
