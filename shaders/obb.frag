#version 330 core
// Entry distance of the pixel centre's unit primary ray into the (dilated)
// oriented box: the slab test (Kay & Kajiya 1986) in the box's own axes, t in
// metres from the camera. MIN blending keeps the nearest box per pixel.

uniform vec2 uViewport;  // width, height in pixels
uniform vec2 uTan;       // tan(fovY/2) * aspect, tan(fovY/2)
uniform vec3 uRight;
uniform vec3 uUp;
uniform vec3 uForward;
uniform float uShrink;   // relative safety margin on the distance

flat in mat3 vAxes;
flat in vec3 vLo;  // the slab box relative to the camera, along its axes
flat in vec3 vHi;

layout(location = 0) out float oDistance;

void main() {
    // GL's window origin is bottom-left: 1 - 2·py/H = 2·y_gl/H - 1 for the centre.
    vec2 s = 2.0 * gl_FragCoord.xy / uViewport - 1.0;
    vec3 dw = normalize(uForward + (s.x * uTan.x) * uRight + (s.y * uTan.y) * uUp);
    // The ray's direction along the box's axes (its origin, the camera, is the
    // vertex shader's: vLo and vHi are the slabs relative to it).
    vec3 d = transpose(vAxes) * dw;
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
