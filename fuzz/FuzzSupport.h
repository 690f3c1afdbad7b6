#pragma once
// Shared by the libFuzzer targets: inputs as files, and a tiny CPU frame over a
// terrain so that fuzzed data reach the ray caster and the shading too.

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include <terracast/core/Camera.h>
#include <terracast/core/Shading.h>
#include <terracast/core/Terrain.h>

namespace terracast::fuzz {

/// Writes the input to a per-process file under /tmp (the parsers under test read
/// paths) and returns its name; the file is reused for every input.
inline std::string inputFile(const std::uint8_t* data, std::size_t size, const char* suffix) {
    static const std::string path = "/tmp/terracast-fuzz-" + std::to_string(::getpid()) + suffix;
    if (FILE* f = std::fopen(path.c_str(), "wb")) {
        if (size) std::fwrite(data, 1, size, f);
        std::fclose(f);
    }
    return path;
}

/// Casts and shades an 8 x 6 frame looking down at the grid's centre from above
/// its highest sample, with the grid and the pyramid walks.
inline void castTinyFrame(const Terrain& terrain, double minHeight, double maxHeight) {
    const HeightField& hf = terrain.heights;
    const glm::dvec3 centre = terrain.frame.worldFromGrid(
        glm::dvec3(0.5 * (hf.width() - 1), 0.5 * (hf.height() - 1), 0.0));
    const double span = double(hf.width() + hf.height());
    const double top = std::isfinite(maxHeight) ? maxHeight : 0.0;
    Camera camera;
    camera.position = glm::dvec3(centre.x, centre.y - span, top + span);
    camera.forward = glm::normalize(glm::dvec3(0.0, 1.0, -1.0));
    camera.right = glm::dvec3(1.0, 0.0, 0.0);
    camera.up = glm::cross(camera.right, camera.forward);
    camera.width = 8;
    camera.height = 6;
    ShadingOptions shading;
    shading.minHeight = minHeight;
    shading.maxHeight = maxHeight;
    shading.shadows = true;
    shading.hazeMeters = 1000.0;
    for (const Traversal traversal : {Traversal::Grid, Traversal::Pyramid}) {
        CastOptions options;
        options.traversal = traversal;
        const HitBuffer hits = castFrame(terrain, camera, options);
        (void)shadeFrame(terrain, camera, hits, shading);
    }
}

}  // namespace terracast::fuzz
