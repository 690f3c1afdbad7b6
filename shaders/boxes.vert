#version 330 core
// Pyramid boxes as instanced unit cubes (36 vertices from gl_VertexID, no vertex
// buffer), or, with uFullscreen, one full-screen triangle per box (boxes near or
// around the camera, which the near plane would clip). Everything is relative to
// the camera: grid x, y are integer sample positions minus the camera's integer
// cell (exact in float), then minus its fraction, so no large values meet.

layout(location = 0) in vec4 aGridXY;    // x0, y0, x1, y1 (grid samples)
layout(location = 1) in vec4 aZRange;    // z0, z1 (DEM units), raster pad (world m), -
layout(location = 2) in vec4 aDilation;  // slab-box dilation per grid axis, -

uniform vec2 uCameraCell;
uniform vec3 uCameraFrac;       // grid x, y minus uCameraCell; grid z
uniform mat3 uViewFromWorld;    // world offset -> (alpha, beta, gamma) in right/up/forward
uniform mat2 uWorldFromGridXY;
uniform float uExaggeration;
uniform vec3 uGridPerWorld;
uniform vec2 uTan;              // tan(fovY/2) * aspect, tan(fovY/2)
uniform bool uFullscreen;

flat out vec3 vLo;  // slab box, grid units relative to the camera
flat out vec3 vHi;

const int kCorner[36] = int[36](0, 2, 6, 0, 6, 4,  1, 5, 7, 1, 7, 3,
                                0, 4, 5, 0, 5, 1,  2, 3, 7, 2, 7, 6,
                                0, 1, 3, 0, 3, 2,  4, 6, 7, 4, 7, 5);

void main() {
    vec3 lo = vec3(aGridXY.xy - uCameraCell - uCameraFrac.xy, aZRange.x - uCameraFrac.z);
    vec3 hi = vec3(aGridXY.zw - uCameraCell - uCameraFrac.xy, aZRange.y - uCameraFrac.z);
    vLo = lo - aDilation.xyz;
    vHi = hi + aDilation.xyz;
    if (uFullscreen) {
        gl_Position = vec4(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID >> 1) * 4 - 1),
                           0.0, 1.0);
        return;
    }
    vec3 pad = aDilation.xyz + aZRange.z * uGridPerWorld;
    int c = kCorner[gl_VertexID];
    vec3 g = vec3((c & 1) != 0 ? hi.x + pad.x : lo.x - pad.x,
                  (c & 2) != 0 ? hi.y + pad.y : lo.y - pad.y,
                  (c & 4) != 0 ? hi.z + pad.z : lo.z - pad.z);
    vec3 s = uViewFromWorld * vec3(uWorldFromGridXY * g.xy, g.z * uExaggeration);
    // No depth test: z = 0 keeps every vertex with gamma > 0 inside the clip volume
    // (the CPU guarantees gamma >= the near distance for these boxes).
    gl_Position = vec4(s.x / uTan.x, s.y / uTan.y, 0.0, s.z);
}
