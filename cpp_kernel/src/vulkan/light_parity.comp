// Light parity shader: light_api.h's light_record over an array of queries,
// with the scene's buffers bound as for the path tracer, so that every record
// compares one to one with PreparedScene.light_records on the CPU. Layout and
// bindings: layout.h.
#version 460
#extension GL_GOOGLE_include_directive : require

#define FL_LIGHT_PARITY_SHADER
#include "fastlerp/light_api.h"

layout(local_size_x = FL_PARITY_WORKGROUP_SIZE) in;

void main() {
  uint i = push.first + gl_GlobalInvocationID.x;
  if (i >= push.end) return;
  records[i] = light_record(push.op, queries[i]);
}
