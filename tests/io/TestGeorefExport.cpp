#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <gdal_priv.h>
#include <catch2/catch.hpp>

#include <terracast/io/GeorefExport.h>
#include <terracast/io/Kml.h>

#include "IoTestSupport.h"

using namespace terracast;
using namespace terracast::test;

namespace {

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// The text between <tag> and </tag>, as a number.
double kmlValue(const std::string& kml, const std::string& tag) {
    const auto open = kml.find("<" + tag + ">");
    REQUIRE(open != std::string::npos);
    const auto start = open + tag.size() + 2;
    const auto close = kml.find("</" + tag + ">", start);
    REQUIRE(close != std::string::npos);
    return std::strtod(kml.substr(start, close - start).c_str(), nullptr);
}

}  // namespace

TEST_CASE("GeorefExport: four Float64 bands with names, NaN nodata, no geotransform", "[io]") {
    TempDir dir;
    GeorefBands bands;
    bands.width = 5;
    bands.height = 3;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int k = 0; k < 15; ++k) {
        const bool sky = k % 4 == 0;
        bands.lonDeg.push_back(sky ? nan : 7.0 + k * 1e-9 + 1.0 / 3.0);
        bands.latDeg.push_back(sky ? nan : 45.0 - k * 1e-9);
        bands.elevation.push_back(sky ? nan : 1234.5678901234 + k);
        bands.distanceMeters.push_back(sky ? nan : 1e4 / (k + 1));
    }
    const auto path = dir.file("view.georef.tif");
    REQUIRE(io::writeGeorefRaster(path, bands, {{"CAMERA", "{\"lat\": 45}"}}, "m").ok());
    for (const auto& e : std::filesystem::directory_iterator(dir.path()))
        REQUIRE(e.path().filename() == "view.georef.tif");  // no temporary left behind

    GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
    REQUIRE(ds);
    REQUIRE(ds->GetRasterXSize() == 5);
    REQUIRE(ds->GetRasterYSize() == 3);
    REQUIRE(ds->GetRasterCount() == 4);
    double gt[6];
    REQUIRE(ds->GetGeoTransform(gt) != CE_None);  // a perspective view has none
    REQUIRE(std::string(ds->GetMetadataItem("LONLAT_CRS")) == "EPSG:4326");
    REQUIRE(std::string(ds->GetMetadataItem("CAMERA")) == "{\"lat\": 45}");
    const char* names[] = {"longitude", "latitude", "elevation", "distance"};
    const std::vector<double>* planes[] = {&bands.lonDeg, &bands.latDeg, &bands.elevation,
                                           &bands.distanceMeters};
    for (int b = 0; b < 4; ++b) {
        GDALRasterBand* band = ds->GetRasterBand(b + 1);
        REQUIRE(band->GetRasterDataType() == GDT_Float64);
        REQUIRE(std::string(band->GetDescription()) == names[b]);
        int hasNodata = 0;
        REQUIRE(std::isnan(band->GetNoDataValue(&hasNodata)));
        REQUIRE(hasNodata);
        std::vector<double> values(15);
        REQUIRE(band->RasterIO(GF_Read, 0, 0, 5, 3, values.data(), 5, 3, GDT_Float64, 0, 0,
                               nullptr) == CE_None);
        for (int k = 0; k < 15; ++k) {
            INFO("band " << names[b] << " value " << k);
            REQUIRE(sameBits(values[std::size_t(k)], (*planes[b])[std::size_t(k)]));
        }
    }
    REQUIRE(std::string(ds->GetRasterBand(3)->GetUnitType()) == "m");
    GDALClose(ds);
}

TEST_CASE("GeorefExport: a missing directory is an error naming the file", "[io]") {
    TempDir dir;
    GeorefBands bands;
    bands.width = bands.height = 1;
    bands.lonDeg = bands.latDeg = bands.elevation = bands.distanceMeters = {1.0};
    const auto r = io::writeGeorefRaster(dir.file("no/such/view.georef.tif"), bands, {});
    REQUIRE_FALSE(r.ok());
    REQUIRE(r.error().find("view.georef.tif") != std::string::npos);
}

TEST_CASE("Kml: the PhotoOverlay carries the camera and the field of view", "[io]") {
    TempDir dir;
    io::PhotoOverlay o;
    o.name = "view <1> & co";
    o.imageHref = "view.png";
    o.pose = GeodeticPose{45.123456789012345, 6.987654321098765, 4321.123, 33.5, -20.25, 1.5};
    o.fovYDeg = 40.0;
    o.width = 1600;
    o.height = 900;
    o.nearMeters = 5000;
    const auto path = dir.file("view.kml");
    REQUIRE(io::writePhotoOverlayKml(path, o).ok());
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    const std::string kml = text.str();
    REQUIRE(kml.find("<PhotoOverlay>") != std::string::npos);
    REQUIRE(kml.find("<href>view.png</href>") != std::string::npos);
    REQUIRE(kml.find("<name>view &lt;1&gt; &amp; co</name>") != std::string::npos);
    REQUIRE(kml.find("<altitudeMode>absolute</altitudeMode>") != std::string::npos);
    REQUIRE(kmlValue(kml, "longitude") == o.pose.lonDeg);
    REQUIRE(kmlValue(kml, "latitude") == o.pose.latDeg);
    REQUIRE(kmlValue(kml, "altitude") == o.pose.heightMeters);
    REQUIRE(kmlValue(kml, "heading") == o.pose.headingDeg);
    REQUIRE(kmlValue(kml, "tilt") == Approx(69.75));
    REQUIRE(kmlValue(kml, "roll") == o.pose.rollDeg);
    REQUIRE(kmlValue(kml, "topFov") == Approx(20.0));
    REQUIRE(kmlValue(kml, "bottomFov") == Approx(-20.0));
    // tan(right) = tan(20°) · 16/9.
    const double right = std::atan(std::tan(20.0 * M_PI / 180.0) * 16.0 / 9.0) * 180.0 / M_PI;
    REQUIRE(kmlValue(kml, "rightFov") == Approx(right));
    REQUIRE(kmlValue(kml, "leftFov") == Approx(-right));
    REQUIRE(kmlValue(kml, "near") == 5000.0);
}

TEST_CASE("GeorefExport: files beside an image are named after it", "[io]") {
    REQUIRE(io::besideImage("out/view.png", ".georef.tif") == "out/view.georef.tif");
    REQUIRE(io::besideImage("view.final.jpg", ".camera.json") == "view.final.camera.json");
}
