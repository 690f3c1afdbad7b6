#pragma once
// The labels' ridge scene (issue 14), shared by render's and the viewer's tests: a
// summit in front of a ridge that the camera sees, one behind it that it does not.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "RasterSupport.h"
#include "io/IoTestSupport.h"

namespace terracast::test {

/// A 30 m UTM 32N DEM: a plain at 500 m, a ridge 1000 m high across rows 60..63,
/// a summit of 1400 m in front of it (row 100) and one of 1050 m behind it (row 20):
/// from ridgeCameraArgs' camera the line to that one passes 26 m below the ridge's top.
inline std::string ridgeDem(const TempDir& dir) {
    const int w = 128, h = 128;
    std::vector<float> v(std::size_t(w * h), 500.0f);
    auto bump = [&](int ci, int cj, double top, double radius) {
        for (int j = 0; j < h; ++j)
            for (int i = 0; i < w; ++i) {
                const double r2 = (i - ci) * (i - ci) + (j - cj) * (j - cj);
                float& s = v[std::size_t(j * w + i)];
                s = std::max(s, float(500.0 + (top - 500.0) * std::exp(-r2 / (radius * radius))));
            }
    };
    for (int j = 60; j <= 63; ++j)
        for (int i = 0; i < w; ++i) v[std::size_t(j * w + i)] = 1000.0f;
    bump(40, 100, 1400.0, 6.0);
    bump(90, 20, 1050.0, 6.0);
    const double gt[6] = {500000.0, 30.0, 0.0, 5000000.0, 0.0, -30.0};
    const std::string path = dir.file("ridge.tif");
    writeGeoTiff(path, w, h, v, 32632, gt);
    return path;
}

/// A camera south of the ridge DEM, 700 m up, looking north, 480x300 pixels.
inline std::string ridgeCameraArgs(const Raster& dem) {
    const glm::dvec2 south = latLonOf(dem, 64, 200);
    return "--camera " + latLon(south, 700.0) + ",0,-4,0 --fov 50 --size 480x300";
}

/// A CSV point file (name,lon,lat) naming the ridge DEM's summits: "Front Peak" (seen)
/// when `front`, "Hidden Peak" (behind the ridge) when `hidden`.
inline std::string ridgePeaksCsv(const TempDir& dir, const Raster& dem, const std::string& name,
                                 bool front = true, bool hidden = true) {
    const glm::dvec2 f = latLonOf(dem, 40, 100), b = latLonOf(dem, 90, 20);
    const std::string path = dir.file(name);
    std::ofstream out(path);
    out.precision(12);
    out << "name,lon,lat\n";
    if (front) out << "Front Peak," << f.y << "," << f.x << "\n";
    if (hidden) out << "Hidden Peak," << b.y << "," << b.x << "\n";
    return path;
}

}  // namespace terracast::test
