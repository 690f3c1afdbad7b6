// SynthDem: the generated terrain is deterministic, georeferenced as asked, and its
// samples are synthHeight's.
#include <cmath>

#include <catch2/catch.hpp>

#include <terracast/io/SynthDem.h>

#include "IoTestSupport.h"

using namespace terracast;
using terracast::test::TempDir;

TEST_CASE("SynthDem: heights are deterministic, seeded and mountain-sized", "[io][synth]") {
    const double a = io::synthHeight(1234.0, 5678.0, 1, 30.0);
    CHECK(io::synthHeight(1234.0, 5678.0, 1, 30.0) == a);
    CHECK(io::synthHeight(1234.0, 5678.0, 2, 30.0) != a);
    double lo = INFINITY, hi = -INFINITY;
    for (int k = 0; k < 400; ++k) {
        const double h = io::synthHeight(97.0 * k, 53.0 * k, 1, 30.0);
        REQUIRE(std::isfinite(h));
        lo = std::min(lo, h);
        hi = std::max(hi, h);
    }
    CHECK(hi - lo > 100.0);  // relief, not a plane
}

TEST_CASE("SynthDem: the GeoTIFF has the asked grid, CRS and synthHeight's samples",
          "[io][synth]") {
    TempDir dir;
    io::SynthOptions o;
    o.size = 64;
    o.seed = 7;
    o.showProgress = false;
    const std::string path = dir.file("synth.tif");
    REQUIRE(io::writeSynthDem(path, o));
    io::ensureGdalRegistered();
    GDALDatasetH ds = GDALOpen(path.c_str(), GA_ReadOnly);
    REQUIRE(ds);
    CHECK(GDALGetRasterXSize(ds) == 64);
    CHECK(GDALGetRasterYSize(ds) == 64);
    double gt[6];
    REQUIRE(GDALGetGeoTransform(ds, gt) == CE_None);
    CHECK(gt[0] == o.originX);
    CHECK(gt[3] == o.originY);
    CHECK(gt[1] == o.cellMeters);
    CHECK(gt[5] == -o.cellMeters);
    OGRSpatialReferenceH srs = GDALGetSpatialRef(ds);
    REQUIRE(srs);
    CHECK(std::string(OSRGetAuthorityCode(srs, nullptr)) == "32632");
    GDALRasterBandH band = GDALGetRasterBand(ds, 1);
    CHECK(GDALGetRasterDataType(band) == GDT_Int16);
    std::vector<float> v(64 * 64);
    REQUIRE(GDALRasterIO(band, GF_Read, 0, 0, 64, 64, v.data(), 64, 64, GDT_Float32, 0, 0) ==
            CE_None);
    GDALClose(ds);
    // Each sample is synthHeight at the pixel centre, rounded to whole metres.
    for (int j = 0; j < 64; j += 7)
        for (int i = 0; i < 64; i += 7) {
            const double x = o.originX + (i + 0.5) * o.cellMeters;
            const double y = o.originY - (j + 0.5) * o.cellMeters;
            CHECK(v[std::size_t(j * 64 + i)] ==
                  float(std::lround(io::synthHeight(x, y, o.seed, o.cellMeters))));
        }

    SECTION("the same options write the same file") {
        const std::string again = dir.file("again.tif");
        REQUIRE(io::writeSynthDem(again, o));
        GDALDatasetH b = GDALOpen(again.c_str(), GA_ReadOnly);
        REQUIRE(b);
        std::vector<float> w(64 * 64);
        REQUIRE(GDALRasterIO(GDALGetRasterBand(b, 1), GF_Read, 0, 0, 64, 64, w.data(), 64, 64,
                             GDT_Float32, 0, 0) == CE_None);
        GDALClose(b);
        CHECK(w == v);
    }
}

TEST_CASE("SynthDem: an unwritable path is an error and leaves no file", "[io][synth]") {
    io::SynthOptions o;
    o.size = 16;
    o.showProgress = false;
    auto r = io::writeSynthDem("/nonexistent-dir/synth.tif", o);
    REQUIRE_FALSE(r);
    CHECK_FALSE(std::filesystem::exists("/nonexistent-dir/synth.tif"));
}
