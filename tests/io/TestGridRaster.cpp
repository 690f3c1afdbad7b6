// One band on a DEM's grid (GridRaster.h): floats converted to the band's type with
// NaN as its nodata, integer values written as they are, read back through GDAL.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <vector>

#include <gdal.h>

#include <catch2/catch.hpp>

#include <terracast/io/GridRaster.h>

#include "IoTestSupport.h"

using namespace terracast;
using namespace terracast::test;

namespace {

io::GridRasterSpec specOf(io::GridRasterType type, double nodata) {
    io::GridRasterSpec spec;
    spec.width = 37;
    spec.height = 29;
    spec.geoTransform = {500000.0, 30.0, 0.0, 5000000.0, 0.0, -30.0};
    spec.type = type;
    spec.nodata = nodata;
    spec.description = "test band";
    return spec;
}

/// Band 1 of `path` as doubles, with its nodata value.
std::vector<double> readBack(const std::string& path, double& nodata, GDALDataType& type) {
    GDALDatasetH ds = GDALOpen(path.c_str(), GA_ReadOnly);
    REQUIRE(ds);
    GDALRasterBandH band = GDALGetRasterBand(ds, 1);
    type = GDALGetRasterDataType(band);
    int has = 0;
    nodata = GDALGetRasterNoDataValue(band, &has);
    REQUIRE(has);
    const int w = GDALGetRasterXSize(ds), h = GDALGetRasterYSize(ds);
    std::vector<double> v(std::size_t(w) * std::size_t(h));
    REQUIRE(GDALRasterIO(band, GF_Read, 0, 0, w, h, v.data(), w, h, GDT_Float64, 0, 0) == CE_None);
    GDALClose(ds);
    return v;
}

}  // namespace

TEST_CASE("GridRaster: bytes and UInt16 values are written as they are", "[io]") {
    const TempDir dir;
    const auto bytesSpec = specOf(io::GridRasterType::Byte, 128);
    std::vector<std::uint8_t> bytes(37 * 29);
    for (std::size_t p = 0; p < bytes.size(); ++p)
        bytes[p] = std::uint8_t(p % 3 == 0 ? 128 : p % 251);
    REQUIRE(io::writeGridRaster(dir.file("bytes.tif"), bytesSpec, bytes));
    double nodata = 0;
    GDALDataType type = GDT_Unknown;
    const auto b = readBack(dir.file("bytes.tif"), nodata, type);
    CHECK(type == GDT_Byte);
    CHECK(nodata == 128.0);
    for (std::size_t p = 0; p < bytes.size(); ++p) REQUIRE(b[p] == double(bytes[p]));

    const auto countsSpec = specOf(io::GridRasterType::UInt16, 65535);
    std::vector<std::uint16_t> counts(37 * 29);
    for (std::size_t p = 0; p < counts.size(); ++p)
        counts[p] = std::uint16_t(p % 5 == 0 ? 65535 : 300 * p % 65000);
    REQUIRE(io::writeGridRaster(dir.file("counts.tif"), countsSpec, counts));
    const auto c = readBack(dir.file("counts.tif"), nodata, type);
    CHECK(type == GDT_UInt16);
    CHECK(nodata == 65535.0);
    for (std::size_t p = 0; p < counts.size(); ++p) REQUIRE(c[p] == double(counts[p]));
}

TEST_CASE("GridRaster: floats become the band's type, NaN its nodata", "[io]") {
    const TempDir dir;
    std::vector<float> values(37 * 29);
    for (std::size_t p = 0; p < values.size(); ++p)
        values[p] = p % 7 == 0 ? std::numeric_limits<float>::quiet_NaN() : float(p) * 0.25f;
    const auto spec = specOf(io::GridRasterType::Float32, -9999.0);
    REQUIRE(io::writeGridRaster(dir.file("floats.tif"), spec, values));
    double nodata = 0;
    GDALDataType type = GDT_Unknown;
    const auto f = readBack(dir.file("floats.tif"), nodata, type);
    CHECK(type == GDT_Float32);
    CHECK(nodata == -9999.0);
    for (std::size_t p = 0; p < values.size(); ++p)
        REQUIRE(f[p] == (std::isnan(values[p]) ? -9999.0 : double(values[p])));
    // Into a Byte band: rounded and clamped.
    const auto byteSpec = specOf(io::GridRasterType::Byte, 128);
    REQUIRE(io::writeGridRaster(dir.file("rounded.tif"), byteSpec, values));
    const auto r = readBack(dir.file("rounded.tif"), nodata, type);
    for (std::size_t p = 0; p < values.size(); ++p)
        REQUIRE(r[p] ==
                (std::isnan(values[p]) ? 128.0 : std::min(255.0, std::round(double(values[p])))));
}

TEST_CASE("GridRaster: integer values of another type than the band's are refused, nothing written",
          "[io]") {
    const TempDir dir;
    const std::vector<std::uint8_t> bytes(37 * 29, 1);
    const auto written =
        io::writeGridRaster(dir.file("wrong.tif"), specOf(io::GridRasterType::UInt16, 0), bytes);
    REQUIRE_FALSE(written);
    CHECK(written.error().find("wrong.tif") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir.file("wrong.tif")));
    // Too few values: refused too.
    const std::vector<std::uint8_t> few(10, 1);
    CHECK_FALSE(io::writeGridRaster(dir.file("few.tif"), specOf(io::GridRasterType::Byte, 0), few));
    CHECK_FALSE(std::filesystem::exists(dir.file("few.tif")));
}
