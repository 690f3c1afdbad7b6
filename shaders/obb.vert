#version 330 core
// The round Earth's pyramid boxes (oriented boxes around shell sectors of the
// ellipsoid, BoxCut.h) as instanced cubes, or with uFullscreen one full-screen
// triangle per box (boxes near or around the camera). Positions are ECEF metres
// relative to the camera, so nothing large meets the float arithmetic.

layout(location = 0) in vec4 aCentre;  // centre - camera; raster pad (m)
layout(location = 1) in vec4 aAxisX;   // unit axis; dilated half extent (m)
layout(location = 2) in vec4 aAxisY;
layout(location = 3) in vec4 aAxisZ;

uniform mat3 uViewFromWorld;  // ECEF offset -> (alpha, beta, gamma) in right/up/forward
uniform vec2 uTan;            // tan(fovY/2) * aspect, tan(fovY/2)
uniform bool uFullscreen;

flat out mat3 vAxes;
flat out vec3 vLo;  // the slab box relative to the camera, along its axes
flat out vec3 vHi;

const int kCorner[36] = int[36](0, 2, 6, 0, 6, 4,  1, 5, 7, 1, 7, 3,
                                0, 4, 5, 0, 5, 1,  2, 3, 7, 2, 7, 6,
                                0, 1, 3, 0, 3, 2,  4, 6, 7, 4, 7, 5);

void main() {
    vAxes = mat3(aAxisX.xyz, aAxisY.xyz, aAxisZ.xyz);
    vec3 halfExtent = vec3(aAxisX.w, aAxisY.w, aAxisZ.w);
    // The camera in the box's frame: the fragments' rays start there.
    vec3 o = -(transpose(vAxes) * aCentre.xyz);
    vLo = -halfExtent - o;
    vHi = halfExtent - o;
    if (uFullscreen) {
        gl_Position = vec4(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID >> 1) * 4 - 1),
                           0.0, 1.0);
        return;
    }
    int c = kCorner[gl_VertexID];
    vec3 h = halfExtent + vec3(aCentre.w);
    vec3 local = vec3((c & 1) != 0 ? h.x : -h.x, (c & 2) != 0 ? h.y : -h.y,
                      (c & 4) != 0 ? h.z : -h.z);
    vec3 s = uViewFromWorld * (aCentre.xyz + vAxes * local);
    // No depth test: z = 0 keeps every vertex with gamma > 0 inside the clip volume
    // (the CPU guarantees gamma >= the near distance for these boxes).
    gl_Position = vec4(s.x / uTan.x, s.y / uTan.y, 0.0, s.z);
}
