// GeoTiffWriter: an RGBA GeoTIFF written in strips reads back with its pixels,
// georeference and alpha band; one not committed leaves nothing behind.
#include <cpl_conv.h>

#include <catch2/catch.hpp>

#include <terracast/io/GeoTiffWriter.h>

#include "IoTestSupport.h"

using namespace terracast;
using terracast::test::TempDir;

namespace {

std::string utm32Wkt() {
    OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
    OSRImportFromEPSG(srs, 32632);
    char* wkt = nullptr;
    OSRExportToWkt(srs, &wkt);
    std::string out = wkt;
    CPLFree(wkt);
    OSRDestroySpatialReference(srs);
    return out;
}

}  // namespace

TEST_CASE("GeoTiffWriter: rows written in strips read back with georeference and alpha",
          "[io][geotiff]") {
    io::ensureGdalRegistered();
    TempDir dir;
    const int w = 19, h = 11;
    std::vector<std::uint8_t> rgba(std::size_t(w) * h * 4);
    for (std::size_t k = 0; k < rgba.size(); ++k) rgba[k] = std::uint8_t((k * 31) & 255);
    const std::array<double, 6> gt{330000, 30, 0, 5100000, 0, -30};
    const std::string path = dir.file("out.tif");
    auto writer = io::RgbaGeoTiffWriter::create(path, w, h, gt, utm32Wkt());
    REQUIRE(writer);
    REQUIRE(writer->writeRows(0, 4, rgba.data()));
    REQUIRE(writer->writeRows(4, h - 4, rgba.data() + std::size_t(4) * w * 4));
    CHECK_FALSE(std::filesystem::exists(path));  // not in place before commit
    REQUIRE(writer->commit());

    GDALDatasetH ds = GDALOpen(path.c_str(), GA_ReadOnly);
    REQUIRE(ds);
    CHECK(GDALGetRasterXSize(ds) == w);
    CHECK(GDALGetRasterYSize(ds) == h);
    CHECK(GDALGetRasterCount(ds) == 4);
    double back[6];
    REQUIRE(GDALGetGeoTransform(ds, back) == CE_None);
    for (int k = 0; k < 6; ++k) CHECK(back[k] == gt[std::size_t(k)]);
    CHECK(std::string(OSRGetAuthorityCode(GDALGetSpatialRef(ds), nullptr)) == "32632");
    CHECK(GDALGetRasterColorInterpretation(GDALGetRasterBand(ds, 4)) == GCI_AlphaBand);
    std::vector<std::uint8_t> read(rgba.size());
    REQUIRE(GDALDatasetRasterIO(ds, GF_Read, 0, 0, w, h, read.data(), w, h, GDT_Byte, 4, nullptr, 4,
                                w * 4, 1) == CE_None);
    GDALClose(ds);
    CHECK(read == rgba);
}

TEST_CASE("GeoTiffWriter: a writer destroyed without commit leaves no file", "[io][geotiff]") {
    TempDir dir;
    const std::string path = dir.file("dropped.tif");
    {
        auto writer = io::RgbaGeoTiffWriter::create(path, 4, 4, {0, 1, 0, 0, 0, -1}, "");
        REQUIRE(writer);
        std::vector<std::uint8_t> rgba(4 * 4 * 4, 200);
        REQUIRE(writer->writeRows(0, 4, rgba.data()));
    }
    CHECK_FALSE(std::filesystem::exists(path));
    std::size_t left = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path())) (void)e, ++left;
    CHECK(left == 0);
}

TEST_CASE("GeoTiffWriter: only .tif/.tiff names in writable directories", "[io][geotiff]") {
    TempDir dir;
    CHECK(io::checkGeoTiffPath(dir.file("a.tif")));
    CHECK(io::checkGeoTiffPath(dir.file("a.tiff")));
    CHECK_FALSE(io::checkGeoTiffPath(dir.file("a.png")));
    CHECK_FALSE(io::checkGeoTiffPath(dir.file("no/such/dir/a.tif")));
}
