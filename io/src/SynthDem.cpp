#include <terracast/io/SynthDem.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <tbb/parallel_for.h>

#include <terracast/io/GdalError.h>
#include <terracast/io/Progress.h>

#include "IoSupport.h"

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

std::uint32_t hash(std::int64_t x, std::int64_t y, std::uint32_t seed) {
    std::uint64_t h = std::uint64_t(x) * 0x9E3779B97F4A7C15ull ^
                      std::uint64_t(y) * 0xC2B2AE3D27D4EB4Full ^ (std::uint64_t(seed) << 32);
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 29;
    return std::uint32_t(h);
}

/// 2-D gradient noise (Perlin 1985 style, quintic fade) in [-1, 1].
double gradientNoise(double x, double y, std::uint32_t seed) {
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = std::int64_t(fx), iy = std::int64_t(fy);
    const double u = x - fx, v = y - fy;
    auto grad = [&](std::int64_t cx, std::int64_t cy, double dx, double dy) {
        const double a = double(hash(cx, cy, seed)) * (6.283185307179586 / 4294967296.0);
        return std::cos(a) * dx + std::sin(a) * dy;
    };
    auto fade = [](double t) { return t * t * t * (t * (t * 6 - 15) + 10); };
    const double n00 = grad(ix, iy, u, v), n10 = grad(ix + 1, iy, u - 1, v);
    const double n01 = grad(ix, iy + 1, u, v - 1), n11 = grad(ix + 1, iy + 1, u - 1, v - 1);
    const double su = fade(u), sv = fade(v);
    return 1.41 * ((n00 * (1 - su) + n10 * su) * (1 - sv) + (n01 * (1 - su) + n11 * su) * sv);
}

}  // namespace

double synthHeight(double x, double y, std::uint32_t seed, double finestMeters) {
    constexpr double kBaseWavelength = 24000.0;  // metres
    // Domain warp gives the ridges their bends.
    const double wx = x + 3000.0 * gradientNoise(x / 18000.0, y / 18000.0, seed + 11);
    const double wy = y + 3000.0 * gradientNoise(x / 18000.0 + 5.2, y / 18000.0 + 1.3, seed + 12);
    const double hills = 0.5 + 0.5 * gradientNoise(wx / 60000.0, wy / 60000.0, seed + 1);
    // Ridged multifractal: each octave weighted by the one before (Musgrave 1994).
    double sum = 0, weight = 1, amplitude = 1, wavelength = kBaseWavelength;
    for (int octave = 0; octave < 20 && wavelength > 2.0 * finestMeters; ++octave) {
        double n =
            1.0 - std::abs(gradientNoise(wx / wavelength, wy / wavelength, seed + 100 + octave));
        n *= n;
        sum += n * amplitude * weight;
        weight = std::clamp(n * 1.8, 0.0, 1.0);
        amplitude *= 0.48;
        wavelength *= 0.5;
    }
    return 250.0 + 900.0 * hills + 2600.0 * hills * sum;
}

Status writeSynthDem(const fs::path& path, const SynthOptions& o) {
    ensureGdalRegistered();
    GdalErrorCapture capture;
    if (o.size < 2 || o.size > 65536)
        return Status::failure(path.string() + ": --size must be in 2..65536, got " +
                               std::to_string(o.size));
    // GDAL writes by path: into a private directory of ours (StagedFile.h).
    auto staged = StagedFile::create(path, StagedFile::Kind::PrivateDirectory, "the DEM");
    if (!staged) return Status::failure(staged.error());
    const fs::path tmp = staged->writePath();

    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
    char** create = nullptr;
    create = CSLSetNameValue(create, "TILED", "YES");
    create = CSLSetNameValue(create, "COMPRESS", "DEFLATE");
    create = CSLSetNameValue(create, "PREDICTOR", "2");
    create = CSLSetNameValue(create, "BIGTIFF", "IF_SAFER");
    create = CSLSetNameValue(create, "NUM_THREADS", "ALL_CPUS");
    GDALDataset* ds = driver->Create(tmp.c_str(), o.size, o.size, 1, GDT_Int16, create);
    CSLDestroy(create);
    if (!ds) return Status::failure(path.string() + ": cannot create GeoTIFF" + capture.detail());

    double gt[6] = {o.originX, o.cellMeters, 0, o.originY, 0, -o.cellMeters};
    ds->SetGeoTransform(gt);
    OGRSpatialReference srs;
    srs.importFromEPSG(o.epsg);
    ds->SetSpatialRef(&srs);
    GDALRasterBand* band = ds->GetRasterBand(1);
    band->SetNoDataValue(-32768);
    band->SetUnitType("m");

    Progress progress("synth " + path.filename().string(), o.showProgress);
    const int rowsPerBand = 256;
    std::vector<std::int16_t> rows(std::size_t(o.size) * std::size_t(rowsPerBand));
    bool ok = true;
    for (int j0 = 0; j0 < o.size && ok; j0 += rowsPerBand) {
        const int n = std::min(rowsPerBand, o.size - j0);
        tbb::parallel_for(0, n, [&](int r) {
            const double y = o.originY - (j0 + r + 0.5) * o.cellMeters;
            for (int i = 0; i < o.size; ++i) {
                const double x = o.originX + (i + 0.5) * o.cellMeters;
                const double h = synthHeight(x, y, o.seed, o.cellMeters);
                rows[std::size_t(r) * std::size_t(o.size) + std::size_t(i)] =
                    std::int16_t(std::clamp(std::lround(h), -32767l, 32767l));
            }
        });
        ok = band->RasterIO(GF_Write, 0, j0, o.size, n, rows.data(), o.size, n, GDT_Int16, 0, 0,
                            nullptr) == CE_None;
        progress.update(double(j0 + n) / double(o.size));
    }
    GDALClose(ds);
    if (!capture.lastError().empty()) ok = false;
    if (!ok) return Status::failure(path.string() + ": writing failed" + capture.detail());
    if (auto done = staged->finish(); !done) return done;
    if (auto done = detail::verifyGdalRaster(staged.value(), o.size, o.size, 1); !done) return done;
    return staged->commit();
}

}  // namespace terracast::io
