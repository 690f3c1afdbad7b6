// render --georef / --kml / --camera-file and terracast pick, checked from outside:
// the georeferenced raster is read with GDAL and compared with our own sampling of
// the DEM (read with GDAL, lon/lat transformed with OGR), and with the camera.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <OpenImageIO/imageio.h>
#include <gdal_priv.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <terracast/core/Picking.h>
#include <terracast/core/Wgs84.h>
#include <terracast/io/Dataset.h>

#include "CliSupport.h"
#include "TestFiles.h"
#include "io/IoTestSupport.h"

using namespace terracast;
using namespace terracast::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// The four bands of a view.georef.tif.
struct GeorefRaster {
    int width = 0, height = 0;
    std::vector<double> lon, lat, elevation, distance;
    std::size_t index(int x, int y) const { return std::size_t(y) * std::size_t(width) + x; }
};

GeorefRaster readGeoref(const std::string& path) {
    io::ensureGdalRegistered();
    GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
    REQUIRE(ds);
    GeorefRaster r;
    r.width = ds->GetRasterXSize();
    r.height = ds->GetRasterYSize();
    REQUIRE(ds->GetRasterCount() == 4);
    std::vector<double>* planes[] = {&r.lon, &r.lat, &r.elevation, &r.distance};
    for (int b = 0; b < 4; ++b) {
        planes[b]->resize(std::size_t(r.width) * std::size_t(r.height));
        REQUIRE(ds->GetRasterBand(b + 1)->RasterIO(GF_Read, 0, 0, r.width, r.height,
                                                   planes[b]->data(), r.width, r.height,
                                                   GDT_Float64, 0, 0, nullptr) == CE_None);
    }
    GDALClose(ds);
    return r;
}

/// The DEM as GDAL reads it, sampled on our own: lon/lat → DEM CRS with OGR, CRS →
/// pixel through the geotransform, the two triangles of the cell (DESIGN.md).
class DemSampler {
  public:
    explicit DemSampler(const std::string& path) {
        io::ensureGdalRegistered();
        GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
        REQUIRE(ds);
        _w = ds->GetRasterXSize();
        _h = ds->GetRasterYSize();
        REQUIRE(ds->GetGeoTransform(_gt) == CE_None);
        REQUIRE(_gt[2] == 0.0);
        REQUIRE(_gt[4] == 0.0);
        _z.resize(std::size_t(_w) * std::size_t(_h));
        GDALRasterBand* band = ds->GetRasterBand(1);
        REQUIRE(band->RasterIO(GF_Read, 0, 0, _w, _h, _z.data(), _w, _h, GDT_Float64, 0, 0,
                               nullptr) == CE_None);
        int has = 0;
        const double nodata = band->GetNoDataValue(&has);
        if (has)
            for (double& z : _z)
                if (z == nodata) z = NAN;
        _srs.importFromWkt(ds->GetProjectionRef());
        _srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        _wgs84.importFromEPSG(4326);
        _wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        _toCrs.reset(OGRCreateCoordinateTransformation(&_wgs84, &_srs));
        REQUIRE(_toCrs);
        GDALClose(ds);
    }
    glm::dvec2 crsFromLonLat(double lon, double lat) const {
        double x = lon, y = lat;
        REQUIRE(_toCrs->Transform(1, &x, &y));
        return {x, y};
    }
    /// Surface height at a lon/lat; NaN outside or in holes.
    double heightAt(double lon, double lat) const {
        const glm::dvec2 c = crsFromLonLat(lon, lat);
        const double gx = (c.x - _gt[0]) / _gt[1] - 0.5, gy = (c.y - _gt[3]) / _gt[5] - 0.5;
        const double eps = 1e-6;
        if (gx < -eps || gy < -eps || gx > _w - 1 + eps || gy > _h - 1 + eps) return NAN;
        const int i = std::clamp(int(std::floor(gx)), 0, _w - 2);
        const int j = std::clamp(int(std::floor(gy)), 0, _h - 2);
        const double u = gx - i, v = gy - j;
        const double h00 = at(i, j), h10 = at(i + 1, j), h01 = at(i, j + 1), h11 = at(i + 1, j + 1);
        if (u >= v) return h00 + (h10 - h00) * u + (h11 - h10) * v;
        return h00 + (h11 - h01) * u + (h01 - h00) * v;
    }

  private:
    double at(int i, int j) const { return _z[std::size_t(j) * std::size_t(_w) + i]; }
    int _w = 0, _h = 0;
    double _gt[6]{};
    std::vector<double> _z;
    OGRSpatialReference _srs, _wgs84;
    std::unique_ptr<OGRCoordinateTransformation> _toCrs;
};

json readJson(const std::string& path) {
    std::ifstream in(path);
    REQUIRE(in);
    return json::parse(in);
}

/// The JSON array a command printed (its stdout may share the stream with warnings).
json printedJson(const std::string& output) {
    const auto a = output.find("[\n"), b = output.rfind(']');
    REQUIRE(a != std::string::npos);
    REQUIRE(b != std::string::npos);
    return json::parse(output.substr(a, b - a + 1));
}

GeodeticPose poseOf(const json& j) {
    return {j["lat"].get<double>(),     j["lon"].get<double>(),   j["height"].get<double>(),
            j["heading"].get<double>(), j["pitch"].get<double>(), j["roll"].get<double>()};
}

/// Reprojects `demPath` with gdalwarp's arguments (e.g. {"-t_srs", "EPSG:32654"}).
void warp(const std::string& demPath, const std::string& out, std::vector<std::string> args) {
    io::ensureGdalRegistered();
    GDALDatasetH src = GDALOpen(demPath.c_str(), GA_ReadOnly);
    REQUIRE(src);
    args.insert(args.end(), {"-r", "bilinear", "-dstnodata", "-32768"});
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    GDALWarpAppOptions* options = GDALWarpAppOptionsNew(argv.data(), nullptr);
    GDALDatasetH dst = GDALWarp(out.c_str(), nullptr, 1, &src, options, nullptr);
    GDALWarpAppOptionsFree(options);
    REQUIRE(dst);
    GDALClose(dst);
    GDALClose(src);
}

std::vector<unsigned char> readPixels(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const auto& spec = in->spec();
    std::vector<unsigned char> px(spec.image_bytes());
    REQUIRE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, px.data()));
    return px;
}

/// Renders the DEM `files` form with --georef and checks the raster against the DEM
/// (several files: GDAL's own VRT mosaic of them) and the camera.
void checkGeorefRaster(const std::vector<std::string>& files, const std::string& cameraArgs) {
    TempDir dir;
    std::string dem = files.front(), fileArgs;
    for (const auto& f : files) fileArgs += quote(f) + " ";
    if (files.size() > 1) {
        dem = dir.file("mosaic.vrt");
        std::vector<const char*> names;
        for (const auto& f : files) names.push_back(f.c_str());
        io::ensureGdalRegistered();
        GDALDatasetH vrt =
            GDALBuildVRT(dem.c_str(), int(names.size()), nullptr, names.data(), nullptr, nullptr);
        REQUIRE(vrt);
        GDALClose(vrt);
    }
    const auto png = dir.file("view.png");
    const auto r = runTerracast("render " + fileArgs + "--no-cache --size 120x80 " + cameraArgs +
                                " --georef -o " + quote(png));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const GeorefRaster raster = readGeoref(dir.file("view.georef.tif"));
    REQUIRE(raster.width == 120);
    REQUIRE(raster.height == 80);
    const json cam = readJson(dir.file("view.camera.json"));
    REQUIRE(cam["size"] == json({120, 80}));

    const DemSampler sampler(dem);
    io::OpenOptions options;
    options.useCache = false;
    auto dataset = io::Dataset::open(files, options);
    REQUIRE(dataset.ok());
    const double exaggeration = cam["exaggeration"].get<double>();
    const EarthModel earth{cam["earth"] == "round", cam["refraction"].get<double>()};
    const Terrain terrain = dataset->terrain(exaggeration, earth);
    const World world = dataset->world(terrain);
    const Camera camera = cameraFromPose(world, poseOf(cam), cam["fov"].get<double>(), 120, 80);
    const double curvature = terrain.round() ? terrain.refraction / wgs84::kMeanRadiusMeters : 0.0;
    const double pixelAngle = 2.0 * camera.tanHalfFovY() / 80.0;
    int ground = 0, sky = 0;
    double worstHeight = 0, worstPixel = 0;
    for (int y = 0; y < raster.height; ++y)
        for (int x = 0; x < raster.width; ++x) {
            const std::size_t p = raster.index(x, y);
            const double lon = raster.lon[p], lat = raster.lat[p], h = raster.elevation[p];
            INFO("pixel " << x << "," << y);
            // NaN in one band is NaN in all: sky.
            REQUIRE(std::isnan(lat) == std::isnan(lon));
            REQUIRE(std::isnan(h) == std::isnan(lon));
            REQUIRE(std::isnan(raster.distance[p]) == std::isnan(lon));
            if (std::isnan(lon)) {
                ++sky;
                continue;
            }
            ++ground;
            // (1) The elevation is the DEM's surface at the lon/lat.
            const double expected = sampler.heightAt(lon, lat);
            REQUIRE(std::isfinite(expected));
            worstHeight = std::max(worstHeight, std::abs(h - expected));
            // (2) lon/lat/elevation seen through the camera: this pixel's centre. A
            // refracted ray reaches the point from above the straight line of sight, by
            // its bend κ d² / 2 over the distance d: κ d / 2 radians, which the bound
            // allows (0 on the flat Earth and with --refraction 0), over the pixel's
            // angle there (smaller off the axis by cos² of the angle from it).
            const glm::dvec3 w = world.worldFromLonLatHeight({lon, lat, h});
            const auto ip = imagePointFromWorld(camera, w);
            REQUIRE(ip);
            const double offAxis = glm::length(camera.dirThrough(x + 0.5, y + 0.5));
            const double bendPixels =
                1.1 * curvature * raster.distance[p] / 2.0 / pixelAngle * offAxis * offAxis;
            worstPixel =
                std::max(worstPixel, glm::length(*ip - glm::dvec2(x + 0.5, y + 0.5)) - bendPixels);
            REQUIRE(raster.distance[p] > 0.0);
        }
    INFO("worst height error " << worstHeight << ", worst reprojection beyond the bend "
                               << worstPixel << " px");
    REQUIRE(worstHeight < 1e-3);
    REQUIRE(worstPixel < 0.01);
    REQUIRE(ground > 120 * 80 / 4);
    REQUIRE(sky > 0);
}

}  // namespace

TEST_CASE("render --georef: elevation is the DEM at the lon/lat, lon/lat project to the pixel",
          "[cli][georef][realdata]") {
    TempDir dir;
    SECTION("the sample (UTM 32N)") {
        checkGeorefRaster({samplePath()},
                          "--look-at 45.85,7.0 --range 15000 --heading 30 --pitch -15");
    }
    SECTION("the sample with straight rays (--refraction 0) and on the flat Earth") {
        checkGeorefRaster({samplePath()},
                          "--look-at 45.85,7.0 --range 15000 --heading 30 --pitch -15 "
                          "--refraction 0");
        checkGeorefRaster({samplePath()},
                          "--look-at 45.85,7.0 --range 15000 --heading 30 --pitch -15 "
                          "--earth flat");
    }
    SECTION("the sample exaggerated 2x") {
        checkGeorefRaster(
            {samplePath()},
            "--look-at 45.9,7.0 --range 12000 --heading 200 --pitch -15 --exaggeration 2");
    }
    SECTION("the sample warped to EPSG:4326") {
        const auto geographic = dir.file("alpine_4326.tif");
        warp(samplePath(), geographic, {"-t_srs", "EPSG:4326"});
        checkGeorefRaster({geographic},
                          "--look-at 45.85,7.0 --range 15000 --heading 30 --pitch -15");
    }
    SECTION("Mount Fuji, SRTM 90 m (geographic)") {
        const auto fuji = dataFile("dem/geographic/mt_fuji_90m.tif");
        if (fuji.empty()) return;
        checkGeorefRaster({fuji},
                          "--look-at 35.3606,138.7274 --range 40000 --heading 20 "
                          "--pitch -10");
    }
    SECTION("two SRTM tiles of the Alps as one mosaic") {
        const auto west = dataFile("hgt/alps/N45E006.hgt");
        const auto east = dataFile("hgt/alps/N45E007.hgt");
        if (west.empty() || east.empty()) return;
        checkGeorefRaster({west, east},
                          "--look-at 45.83,6.98 --range 30000 --heading 100 "
                          "--pitch -12");
    }
    SECTION("SRTM around Mount Washington (N44W072)") {
        const auto hgt = dataFile("hgt/single/N44W072.hgt");
        if (hgt.empty()) return;
        checkGeorefRaster({hgt}, "--look-at 44.27,-71.30 --range 25000 --heading 330 --pitch -15");
    }
    SECTION("Mount Fuji warped to UTM 54N") {
        const auto fuji = dataFile("dem/geographic/mt_fuji_90m.tif");
        if (fuji.empty()) return;
        const auto utm = dir.file("fuji_utm54.tif");
        warp(fuji, utm, {"-t_srs", "EPSG:32654", "-tr", "90", "90"});
        checkGeorefRaster({utm},
                          "--look-at 35.3606,138.7274 --range 40000 --heading 20 "
                          "--pitch -10");
    }
}

TEST_CASE("pick: the georef raster's values at its pixels, whatever the traversal",
          "[cli][georef]") {
    TempDir dir;
    const auto png = dir.file("view.png");
    const std::string common = quote(samplePath()) + " --no-cache";
    const auto r = runTerracast("render " + common +
                                " --size 90x60 --heading 40 --pitch -12 --georef -o " + quote(png));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const GeorefRaster raster = readGeoref(dir.file("view.georef.tif"));
    // Corners, the centre and a sky pixel (the raster says which).
    std::vector<std::pair<int, int>> pixels{{0, 0}, {89, 59}, {45, 30}, {0, 59}, {89, 0}};
    for (int k = 0; k < 90 * 60; ++k)
        if (std::isnan(raster.lon[std::size_t(k)])) {
            pixels.emplace_back(k % 90, k / 90);
            break;
        }
    std::string args;
    for (auto [x, y] : pixels) args += " --pixel " + std::to_string(x) + "," + std::to_string(y);
    const DemSampler sampler(samplePath());
    const auto camFile = quote(dir.file("view.camera.json"));
    json first;
    for (const char* traversal : {"pyramid", "grid", "raster+pyramid"}) {
        const auto p = runTerracast("pick " + common + " --camera-file " + camFile +
                                    " --traversal " + traversal + args);
        INFO(traversal << ": " << p.output);
        REQUIRE(p.exitCode == 0);
        const json picks = printedJson(p.output);
        REQUIRE(picks.size() == pixels.size());
        bool sawSky = false;
        for (std::size_t k = 0; k < pixels.size(); ++k) {
            const auto [x, y] = pixels[k];
            const json& pick = picks[k];
            REQUIRE(pick["pixel"] == json({x, y}));
            const std::size_t i = raster.index(x, y);
            if (std::isnan(raster.lon[i])) {
                REQUIRE(pick["sky"] == true);
                REQUIRE_FALSE(pick.contains("lon"));
                sawSky = true;
                continue;
            }
            // Exactly the raster's doubles.
            REQUIRE(pick["lon"].get<double>() == raster.lon[i]);
            REQUIRE(pick["lat"].get<double>() == raster.lat[i]);
            REQUIRE(pick["elevation"].get<double>() == raster.elevation[i]);
            REQUIRE(pick["distance"].get<double>() == raster.distance[i]);
            // CRS x/y are UTM metres: the lon/lat through PROJ.
            const glm::dvec2 crs = sampler.crsFromLonLat(raster.lon[i], raster.lat[i]);
            REQUIRE(pick["x"].get<double>() == Approx(crs.x).margin(1e-4));
            REQUIRE(pick["y"].get<double>() == Approx(crs.y).margin(1e-4));
            REQUIRE(std::abs(pick["x"].get<double>() - raster.lon[i]) > 1000.0);
        }
        REQUIRE(sawSky);
        if (first.is_null())
            first = picks;
        else
            REQUIRE(picks == first);
    }
}

TEST_CASE("pick: bad pixels are one clear error", "[cli][georef]") {
    const std::string cmd = "pick " + quote(samplePath()) + " --no-cache --size 100x50 ";
    for (const char* bad :
         {"--pixel 100,10", "--pixel -1,0", "--pixel 5,50", "--pixel 1.5,2", "--pixel 7"}) {
        const auto r = runTerracast(cmd + bad);
        INFO(bad << ": " << r.output);
        REQUIRE(r.exitCode == 1);
        REQUIRE(r.output.find("--pixel") != std::string::npos);
    }
}

TEST_CASE("render --camera-file: the view again, bit for bit", "[cli][georef]") {
    TempDir dir;
    const std::string common = quote(samplePath()) + " --no-cache";
    const auto a = dir.file("a.png"), b = dir.file("b.png"), c = dir.file("c.png");
    // An orbit camera (its pose is derived) at an odd size, fov and exaggeration.
    auto r = runTerracast("render " + common +
                          " --look-at 45.95,7.1 --range 9000 --heading 123.4 --pitch -17.3 "
                          "--size 97x61 --fov 52.5 --exaggeration 1.7 --georef -o " +
                          quote(a));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const auto camFile = dir.file("a.camera.json");
    r = runTerracast("render " + common + " --camera-file " + quote(camFile) + " -o " + quote(b));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    REQUIRE(readPixels(a) == readPixels(b));
    auto spec = OIIO::ImageInput::open(b);
    REQUIRE(spec->spec().width == 97);
    REQUIRE(spec->spec().height == 61);
    // The image itself carries the camera (PNG text chunk; TIFF ImageDescription).
    for (const char* ext : {"png", "tif"}) {
        const auto image = dir.file(std::string("a2.") + ext);
        r = runTerracast("render " + common + " --camera-file " + quote(camFile) + " -o " +
                         quote(image));
        REQUIRE(r.exitCode == 0);
        const auto again = dir.file(std::string("from_") + ext + ".png");
        r = runTerracast("render " + common + " --camera-file " + quote(image) + " -o " +
                         quote(again));
        INFO(ext << ": " << r.output);
        REQUIRE(r.exitCode == 0);
        REQUIRE(readPixels(a) == readPixels(again));
    }
    // The camera file is also a one-camera --path.
    r = runTerracast("render " + common + " --size 97x61 --exaggeration 1.7 --path " +
                     quote(camFile) + " -o " + quote(dir.file("p_%d.png")));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    REQUIRE(readPixels(a) == readPixels(dir.file("p_0.png")));
    // The pose round-trips through the written file exactly.
    r = runTerracast("render " + common + " --camera-file " + quote(camFile) + " --georef -o " +
                     quote(c));
    REQUIRE(r.exitCode == 0);
    const json ca = readJson(camFile), cc = readJson(dir.file("c.camera.json"));
    for (const char* key :
         {"lat", "lon", "height", "heading", "pitch", "roll", "fov", "exaggeration", "size"})
        REQUIRE(ca[key] == cc[key]);
    REQUIRE(ca["crs"]["epsg"] == 32632);
    REQUIRE(ca["datasets"].size() == 1);
    // Something else is one clear error.
    const auto junk = dir.file("junk.txt");
    std::ofstream(junk) << "not a camera\n";
    r = runTerracast("render " + common + " --camera-file " + quote(junk) + " -o " +
                     quote(dir.file("d.png")));
    REQUIRE(r.exitCode == 1);
    REQUIRE(r.output.find("neither a camera JSON file nor an image") != std::string::npos);
    // A camera file does not combine with another camera.
    r = runTerracast("render " + common + " --camera-file " + quote(camFile) +
                     " --camera 45.9,7.0,5000,0,-10 -o " + quote(dir.file("d.png")));
    REQUIRE(r.exitCode == 1);
    REQUIRE(r.output.find("--camera-file") != std::string::npos);
    REQUIRE_FALSE(fs::exists(dir.file("d.png")));
}

TEST_CASE("render: the image carries its camera (EXIF GPS in JPEG, text in PNG and TIFF)",
          "[cli][georef]") {
    TempDir dir;
    const std::string common = quote(samplePath()) + " --no-cache --size 64x40";
    const std::string camera = " --camera 45.85,7.05,4200.5,-30,-15,2";
    for (const char* ext : {"png", "jpg", "tif"}) {
        const auto out = dir.file(std::string("view.") + ext);
        const auto r = runTerracast("render " + common + camera + " -o " + quote(out));
        INFO(ext << ": " << r.output);
        REQUIRE(r.exitCode == 0);
        auto in = OIIO::ImageInput::open(out);
        REQUIRE(in);
        const OIIO::ImageSpec& spec = in->spec();
        // Every format: the camera JSON as the image description.
        const json cam = json::parse(spec.get_string_attribute("ImageDescription"));
        REQUIRE(cam["lat"] == 45.85);
        REQUIRE(cam["lon"] == 7.05);
        REQUIRE(cam["height"] == 4200.5);
        REQUIRE(cam["heading"] == -30.0);
        REQUIRE(cam["pitch"] == -15.0);
        REQUIRE(cam["roll"] == 2.0);
        REQUIRE(cam["size"] == json({64, 40}));
        if (std::string(ext) == "png")
            REQUIRE(json::parse(spec.get_string_attribute("terracast:camera")) == cam);
        if (std::string(ext) == "jpg") {
            const OIIO::ParamValue* lat = spec.find_attribute("GPS:Latitude");
            const OIIO::ParamValue* lon = spec.find_attribute("GPS:Longitude");
            REQUIRE(lat);
            REQUIRE(lon);
            REQUIRE(lat->type().basetype == OIIO::TypeDesc::FLOAT);
            REQUIRE(lat->type().arraylen == 3);
            const float* d = static_cast<const float*>(lat->data());
            REQUIRE(d[0] + d[1] / 60.0 + d[2] / 3600.0 == Approx(45.85).margin(1e-6));
            const float* e = static_cast<const float*>(lon->data());
            REQUIRE(e[0] + e[1] / 60.0 + e[2] / 3600.0 == Approx(7.05).margin(1e-6));
            REQUIRE(spec.get_string_attribute("GPS:LatitudeRef") == "N");
            REQUIRE(spec.get_string_attribute("GPS:LongitudeRef") == "E");
            REQUIRE(spec.get_float_attribute("GPS:Altitude") == Approx(4200.5).margin(1e-2));
            REQUIRE(spec.get_float_attribute("GPS:ImgDirection") == Approx(330.0).margin(1e-3));
            REQUIRE(spec.get_string_attribute("GPS:ImgDirectionRef") == "T");
        }
    }
}

TEST_CASE("render --kml: a PhotoOverlay with the view's camera", "[cli][georef]") {
    TempDir dir;
    const auto png = dir.file("view.png"), kmlPath = dir.file("view.kml");
    const auto r = runTerracast("render " + quote(samplePath()) +
                                " --no-cache --size 80x50 --fov 40 --heading 15 --pitch -20 "
                                "--georef --kml " +
                                quote(kmlPath) + " -o " + quote(png));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const std::string kml = fileText(kmlPath);
    auto value = [&](const std::string& tag) {
        const auto a = kml.find("<" + tag + ">");
        REQUIRE(a != std::string::npos);
        const auto start = a + tag.size() + 2;
        return std::strtod(kml.substr(start, kml.find('<', start) - start).c_str(), nullptr);
    };
    const json cam = readJson(dir.file("view.camera.json"));
    REQUIRE(value("longitude") == cam["lon"].get<double>());
    REQUIRE(value("latitude") == cam["lat"].get<double>());
    REQUIRE(value("altitude") == cam["height"].get<double>());
    REQUIRE(value("heading") == cam["heading"].get<double>());
    REQUIRE(value("tilt") == Approx(cam["pitch"].get<double>() + 90.0));
    REQUIRE(value("topFov") == Approx(20.0));
    REQUIRE(value("near") > 0.0);
    REQUIRE(kml.find("<href>view.png</href>") != std::string::npos);
}

TEST_CASE("render: --georef, --kml and --camera-file are for one view", "[cli][georef]") {
    TempDir dir;
    const auto path = dir.file("path.json");
    std::ofstream(path) << R"([{"lat": 45.85, "lon": 7.0, "height": 5000, "pitch": -10}])";
    const auto r = runTerracast("render " + quote(samplePath()) + " --no-cache --path " +
                                quote(path) + " --georef -o " + quote(dir.file("f_%d.png")));
    INFO(r.output);
    REQUIRE(r.exitCode == 1);
    REQUIRE(r.output.find("--path") != std::string::npos);
    REQUIRE_FALSE(fs::exists(dir.file("f_0.png")));
}

TEST_CASE("render --georef: a DEM without CRS says its bands 1-2 are not lon/lat",
          "[cli][georef]") {
    TempDir dir;
    const auto dem = dir.file("nocrs.tif");
    std::vector<float> values(64 * 64);
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i)
            values[std::size_t(j * 64 + i)] = float(20.0 * std::sin(i * 0.2) * std::cos(j * 0.15));
    writeGeoTiff(dem, 64, 64, values, 0, nullptr);
    const auto png = dir.file("view.png");
    const auto r =
        runTerracast("render " + quote(dem) + " --no-cache --size 40x30 --georef -o " + quote(png));
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    GDALDataset* ds =
        static_cast<GDALDataset*>(GDALOpen(dir.file("view.georef.tif").c_str(), GA_ReadOnly));
    REQUIRE(ds);
    REQUIRE(std::string(ds->GetMetadataItem("LONLAT_CRS")).rfind("none", 0) == 0);
    REQUIRE(ds->GetRasterBand(1)->GetMetadataItem("CRS") == nullptr);
    GDALClose(ds);
}
