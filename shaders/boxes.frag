#version 330 core
// Exact entry distance of the pixel centre's primary ray into the (dilated) box:
// a slab test in grid space (Kay & Kajiya 1986), t in world metres along the unit
// world direction. MIN blending keeps the nearest box per pixel. Misses discard.

uniform vec2 uViewport;   // width, height in pixels
uniform vec2 uTan;        // tan(fovY/2) * aspect, tan(fovY/2)
uniform vec3 uRight;
uniform vec3 uUp;
uniform vec3 uForward;
uniform mat2 uGridFromWorldXY;
uniform float uExaggeration;
uniform float uShrink;    // relative safety margin on the distance

flat in vec3 vLo;
flat in vec3 vHi;

layout(location = 0) out float oDistance;

void main() {
    // GL's window origin is bottom-left: 1 - 2·py/H = 2·y_gl/H - 1 for the centre.
    vec2 s = 2.0 * gl_FragCoord.xy / uViewport - 1.0;
    vec3 dw = normalize(uForward + (s.x * uTan.x) * uRight + (s.y * uTan.y) * uUp);
    vec3 d = vec3(uGridFromWorldXY * dw.xy, dw.z / uExaggeration);
    float tEnter = 0.0;
    float tExit = 3.0e38;
    for (int k = 0; k < 3; ++k) {
        if (abs(d[k]) < 1e-30) {
            if (vLo[k] > 0.0 || vHi[k] < 0.0) discard;
        } else {
            float a = vLo[k] / d[k];
            float b = vHi[k] / d[k];
            tEnter = max(tEnter, min(a, b));
            tExit = min(tExit, max(a, b));
        }
    }
    if (tEnter > tExit) discard;
    oDistance = tEnter - tEnter * uShrink;
}
