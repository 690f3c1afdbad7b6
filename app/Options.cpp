#include "Options.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <glm/gtc/constants.hpp>

#include <terracast/io/InputFile.h>

namespace terracast::app {

void warn(const std::string& message) {
    std::fprintf(stderr, "terracast: warning: %s\n", message.c_str());
}

std::vector<double> parseNumbers(const std::string& text, const std::string& option) {
    std::vector<double> values;
    std::stringstream in(text);
    for (std::string item; std::getline(in, item, ',');) {
        std::size_t used = 0;
        double v = 0;
        try {
            v = std::stod(item, &used);
        } catch (...) {
            used = 0;
        }
        while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
        if (item.empty() || used != item.size() || !std::isfinite(v))
            throw UserError{option + " '" + text + "': '" + item + "' is not a finite number"};
        values.push_back(v);
    }
    return values;
}

void DatasetOptions::add(CLI::App& cmd) {
    cmd.add_option("files", files,
                   "DEM files forming one dataset (GeoTIFF, .hgt, .hgt.zip, DTED, VRT, ...)")
        ->required();
    cmd.add_option("--cache-dir", cacheDir,
                   "cache directory (default $XDG_CACHE_HOME/terracast or ~/.cache/terracast)");
    cmd.add_flag("--no-cache", noCache, "work in memory, write no cache file");
    cmd.add_option("--tile-size", pyramidTile,
                   "cells per side of a pyramid level-0 box (power of two)")
        ->check(CLI::Range(1, 4096));
}

io::Dataset DatasetOptions::open() const {
    if (pyramidTile <= 0 || (pyramidTile & (pyramidTile - 1)) != 0)
        throw UserError{"--tile-size " + std::to_string(pyramidTile) + ": must be a power of two"};
    io::OpenOptions options;
    if (!cacheDir.empty()) options.cacheDir = cacheDir;
    options.useCache = !noCache;
    options.pyramidTileLog2 = int(std::lround(std::log2(pyramidTile)));
    options.warn = [](const std::string& m) { warn(m); };
    auto dataset = io::Dataset::open(files, options);
    if (!dataset) throw UserError{dataset.error()};
    return std::move(dataset).value();
}

void ImageryOptions::add(CLI::App& cmd) {
    cmd.add_option("--imagery", files,
                   "imagery draped over the terrain: any GDAL raster (GeoTIFF, JPEG/PNG with a "
                   "world file, ...); several files mosaic, later ones on top");
    cmd.add_option("--bands", bands,
                   "imagery bands to show: R,G,B (e.g. 3,2,1 for Landsat), R,G,B,A, GREY or "
                   "GREY,A (default: the RGB(A) bands, else 1,2,3)");
    cmd.add_option("--shade-imagery", shadeImagery,
                   "how much hillshade and shadows darken the imagery: 0 (its own colours) .. 1")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
}

io::Imagery ImageryOptions::load(const io::Dataset& dataset) const {
    if (files.empty()) return io::Imagery();
    io::ImageryOptions options;
    if (!bands.empty())
        for (double b : parseNumbers(bands, "--bands")) {
            if (b != std::floor(b) || b < 1 || b > 65535)
                throw UserError{"--bands '" + bands + "': band numbers start at 1"};
            options.bands.push_back(int(b));
        }
    options.useCache = !dataset.info().cachePath.empty();
    options.cacheWritable = dataset.info().cacheWritable;
    options.warn = [](const std::string& m) { warn(m); };
    auto imagery = io::Imagery::load(files, dataset, options);
    if (!imagery) throw UserError{imagery.error()};
    return std::move(imagery).value();
}

void ImageryOptions::apply(const io::Imagery& imagery, ShadingOptions& shading) const {
    shading.imagery = imagery.layers();
    shading.imageryShade = shadeImagery;
}

void printImageryStats(const io::Imagery& imagery) {
    for (const auto& s : imagery.sources())
        if (s.overlaps)
            std::fprintf(stderr, "imagery %s: %s, cache %s\n", s.file.c_str(),
                         s.description.c_str(),
                         s.cachePath.empty() ? "none" : (s.cacheHit ? "hit" : "written"));
    if (!imagery.sources().empty())
        std::fprintf(stderr, "imagery prepared in %.3f s\n", imagery.prepareSeconds());
}

void EarthOptions::add(CLI::App& cmd) {
    cmd.add_option("--earth", earth,
                   "round: WGS84 with Earth curvature (the default); flat: the DEM's map plane, "
                   "no curvature (DEMs without a CRS are always flat)")
        ->capture_default_str();
    cmd.add_option("--refraction", refraction,
                   "terrestrial refraction coefficient k: rays bend towards the Earth with "
                   "curvature k/R (0: straight rays; round Earth only)")
        ->capture_default_str();
}

EarthModel EarthOptions::model() const {
    if (earth != "round" && earth != "flat")
        throw UserError{"--earth '" + earth + "': expected round or flat"};
    if (!(refraction >= -1.0 && refraction <= 1.0))
        throw UserError{"--refraction must be in -1..1 (0.13 is standard, 0 geometric)"};
    return {earth == "round", refraction};
}

void ViewOptions::add(CLI::App& cmd) {
    cmd.add_option("--camera", camera,
                   "camera pose LAT,LON,HEIGHT,HEADING,PITCH[,ROLL] (degrees; metres; heading "
                   "clockwise from north; pitch 0 level, -90 down)");
    cmd.add_option("--look-at", lookAt,
                   "orbit focus LAT,LON[,HEIGHT] (height default: the terrain)");
    cmd.add_option("--range", range, "orbit: distance from the focus in metres");
    cmd.add_option("--heading", heading, "orbit: heading in degrees clockwise from north");
    cmd.add_option("--pitch", pitch, "orbit: pitch in degrees (negative looks down)");
    cmd.add_option("--fov", fovDeg, "vertical field of view in degrees");
    cmd.add_option("--size", size, "image size WxH");
    cmd.add_option("--exaggeration", exaggeration, "vertical exaggeration");
    earth.add(cmd);
}

std::pair<int, int> ViewOptions::imageSize() const {
    constexpr int kMaxSide = 16384;
    int w = 0, h = 0;
    char x = 0, extra = 0;
    std::istringstream in(size);
    if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || (in >> extra))
        throw UserError{"--size '" + size + "': expected WIDTHxHEIGHT, e.g. 1280x720"};
    if (w < 1 || h < 1 || w > kMaxSide || h > kMaxSide)
        throw UserError{"--size '" + size + "': each side must be in 1.." +
                        std::to_string(kMaxSide)};
    return {w, h};
}

namespace {

/// World bounds of the grid's samples (x, y), and the world centre.
struct Footprint {
    glm::dvec2 centre;
    double radius;
};

Footprint footprintOf(const io::Dataset& dataset, double exaggeration) {
    const GridFrame frame = dataset.gridFrame(exaggeration);
    const double w = dataset.heights().width() - 1, h = dataset.heights().height() - 1;
    const glm::dvec3 c = frame.worldFromGrid({0.5 * w, 0.5 * h, 0.0});
    double r = 0;
    for (glm::dvec2 g : {glm::dvec2(0, 0), glm::dvec2(w, 0), glm::dvec2(0, h), glm::dvec2(w, h)}) {
        const glm::dvec3 p = frame.worldFromGrid({g.x, g.y, 0.0});
        r = std::max(r, glm::length(glm::dvec2(p.x - c.x, p.y - c.y)));
    }
    return {{c.x, c.y}, r};
}

/// The smallest orbit range at which the dataset's whole bounding box is in view
/// (on the round Earth: its border, sampled, which bounds the curved surface).
double fittingRange(const io::Dataset& dataset, const World& world, OrbitPose orbit,
                    double focusHeight, double fovDeg, int width, int height) {
    const double w = dataset.heights().width() - 1, h = dataset.heights().height() - 1;
    const io::DatasetInfo& info = dataset.info();
    std::vector<glm::dvec3> corners;
    const int steps = world.isRound() ? 8 : 1;
    for (int k = 0; k <= steps; ++k) {
        const double f = double(k) / steps;
        for (const glm::dvec2 g : {glm::dvec2(f * w, 0), glm::dvec2(f * w, h), glm::dvec2(0, f * h),
                                   glm::dvec2(w, f * h)})
            for (double gz : {info.minHeight, info.maxHeight})
                corners.push_back(world.worldFromGrid({g.x, g.y, gz}));
    }
    auto fits = [&](double range) {
        orbit.rangeMeters = range;
        const GeodeticPose pose = poseFromOrbit(world, orbit, focusHeight);
        const Camera cam = cameraFromPose(world, pose, fovDeg, width, height);
        const double ty = cam.tanHalfFovY(), tx = ty * cam.aspect();
        for (const glm::dvec3& c : corners) {
            const glm::dvec3 v = c - cam.position;
            const double z = glm::dot(v, cam.forward);
            if (z <= 0.0) return false;
            if (std::abs(glm::dot(v, cam.right)) > 0.95 * tx * z) return false;
            if (std::abs(glm::dot(v, cam.up)) > 0.95 * ty * z) return false;
        }
        return true;
    };
    const double radius = footprintOf(dataset, world.exaggeration()).radius;
    double lo = 0.01 * radius, hi = 1000.0 * radius;
    if (!fits(hi)) return 1.5 * radius / std::tan(glm::radians(fovDeg) / 2);
    for (int k = 0; k < 60; ++k) {
        const double mid = std::sqrt(lo * hi);
        (fits(mid) ? hi : lo) = mid;
    }
    return hi;
}

}  // namespace

CameraSpec ViewOptions::spec() const {
    if (!camera.empty() && !lookAt.empty())
        throw UserError{"--camera and --look-at are two ways to place the camera: give one"};
    CameraSpec spec;
    spec.fovDeg = fovDeg;
    if (!camera.empty()) {
        const auto v = parseNumbers(camera, "--camera");
        if (v.size() != 5 && v.size() != 6)
            throw UserError{"--camera '" + camera +
                            "': expected LAT,LON,HEIGHT,HEADING,PITCH[,ROLL]"};
        spec.pose = GeodeticPose{v[0], v[1], v[2], v[3], v[4], v.size() == 6 ? v[5] : 0.0};
        return spec;
    }
    if (!lookAt.empty() || range) {
        OrbitPose orbit;
        orbit.headingDeg = heading;
        orbit.pitchDeg = pitch;
        orbit.rangeMeters = range.value_or(0.0);
        orbit.latDeg = NAN;  // NaN: the dataset's centre
        orbit.lonDeg = NAN;
        if (!lookAt.empty()) {
            const auto v = parseNumbers(lookAt, "--look-at");
            if (v.size() != 2 && v.size() != 3)
                throw UserError{"--look-at '" + lookAt + "': expected LAT,LON[,HEIGHT]"};
            orbit.latDeg = v[0];
            orbit.lonDeg = v[1];
            if (v.size() == 3) orbit.heightMeters = v[2];
        }
        if (range && !(*range > 0.0)) throw UserError{"--range must be positive"};
        spec.orbit = orbit;
        return spec;
    }
    if (heading != 0.0 || pitch != -35.0) {
        OrbitPose orbit;
        orbit.headingDeg = heading;
        orbit.pitchDeg = pitch;
        orbit.rangeMeters = 0.0;
        orbit.latDeg = orbit.lonDeg = NAN;
        spec.orbit = orbit;
    }
    return spec;
}

Terrain ViewOptions::terrain(const io::Dataset& dataset) const {
    if (!(std::isfinite(exaggeration) && exaggeration > 0.0 && exaggeration <= 1000.0))
        throw UserError{"--exaggeration must be in (0, 1000]"};
    return dataset.terrain(exaggeration, earth.model());
}

double datasetRadiusMeters(const io::Dataset& dataset) { return footprintOf(dataset, 1.0).radius; }

// Heights beyond this are typing errors: the default view of a whole-Earth DEM
// (ETOPO1) sits about 30,000 km up.
constexpr double kMaxHeightMeters = 1e8;

Camera resolveCamera(const io::Dataset& dataset, const World& world, const CameraSpec& spec,
                     int width, int height) {
    const GeodeticPose pose = resolvePose(dataset, world, spec, width, height);
    return cameraFromPose(world, pose, spec.fovDeg, width, height);
}

GeodeticPose resolvePose(const io::Dataset& dataset, const World& world, const CameraSpec& spec,
                         int width, int height) {
    const double fovDeg = spec.fovDeg;
    const double exaggeration = world.exaggeration();
    if (!(fovDeg >= 0.1 && fovDeg <= 170.0))
        throw UserError{"--fov " + std::to_string(fovDeg) + ": must be in 0.1..170 degrees"};
    if (!(std::isfinite(exaggeration) && exaggeration > 0.0 && exaggeration <= 1000.0))
        throw UserError{"--exaggeration must be in (0, 1000]"};
    const GeoReference& geo = dataset.geo();
    const io::DatasetInfo& info = dataset.info();
    const bool geographic = geo.isGeographic();
    auto checkLatLon = [&](double lat, double lon, const std::string& what) {
        if (!std::isfinite(lat) || !std::isfinite(lon))
            throw UserError{what + ": latitude and longitude must be finite numbers"};
        if (geographic && (lat < -90.0 || lat > 90.0 || lon < -540.0 || lon > 540.0))
            throw UserError{what + ": latitude must be in -90..90 and longitude in -180..180"};
    };
    auto checkAngles = [](double heading, double pitch, double roll) {
        if (!std::isfinite(heading)) throw UserError{"camera heading must be a finite number"};
        if (!(pitch >= -90.0 && pitch <= 90.0))
            throw UserError{"camera pitch " + std::to_string(pitch) + " must be in -90..90"};
        if (!(roll >= -180.0 && roll <= 180.0)) throw UserError{"camera roll must be in -180..180"};
    };

    GeodeticPose pose;
    if (spec.pose) {
        pose = *spec.pose;
        checkLatLon(pose.latDeg, pose.lonDeg, "camera");
        checkAngles(pose.headingDeg, pose.pitchDeg, pose.rollDeg);
        if (!(std::abs(pose.heightMeters) < kMaxHeightMeters))
            throw UserError{"camera height " + std::to_string(pose.heightMeters) +
                            " m is outside any sensible range (|height| < 100,000 km)"};
    } else {
        OrbitPose orbit;
        if (spec.orbit)
            orbit = *spec.orbit;
        else
            orbit.rangeMeters = 0.0;
        checkAngles(orbit.headingDeg, orbit.pitchDeg, 0.0);
        if (std::isnan(orbit.latDeg) || !spec.orbit) {
            // The dataset's centre, at its middle height.
            const Footprint fp = footprintOf(dataset, exaggeration);
            const glm::dvec3 llh = geo.lonLatHeightFromWorld({fp.centre.x, fp.centre.y, 0.0});
            orbit.lonDeg = llh.x;
            orbit.latDeg = llh.y;
            if (!orbit.heightMeters) orbit.heightMeters = 0.5 * (info.minHeight + info.maxHeight);
        }
        checkLatLon(orbit.latDeg, orbit.lonDeg, "look-at");
        const double focusHeight = orbit.heightMeters
                                       ? *orbit.heightMeters
                                       : dataset.heightAt(orbit.lonDeg, orbit.latDeg)
                                             .value_or(0.5 * (info.minHeight + info.maxHeight));
        if (!std::isfinite(focusHeight) || !(std::abs(focusHeight) < kMaxHeightMeters))
            throw UserError{"look-at height is outside any sensible range"};
        if (!(orbit.rangeMeters > 0.0))
            orbit.rangeMeters =
                fittingRange(dataset, world, orbit, focusHeight, fovDeg, width, height);
        if (!(orbit.rangeMeters > 0.0 && orbit.rangeMeters < 1e8))
            throw UserError{"--range must be in (0, 1e8) metres"};
        pose = poseFromOrbit(world, orbit, focusHeight);
        if (!(std::abs(pose.heightMeters) < kMaxHeightMeters))
            throw UserError{"camera height is outside any sensible range (|height| < 100,000 km)"};
    }

    const Footprint fp = footprintOf(dataset, exaggeration);
    // How far the camera is from the dataset, horizontally: on the round Earth the
    // chord between the grid's centre and the camera's nadir on the ellipsoid.
    double away = 0;
    if (world.isRound()) {
        const glm::dvec3 centre = world.worldFromGrid(
            {0.5 * (dataset.heights().width() - 1), 0.5 * (dataset.heights().height() - 1), 0.0});
        away = glm::length(world.worldFromLonLatHeight({pose.lonDeg, pose.latDeg, 0.0}) - centre);
    } else {
        const Camera cam = cameraFromPose(world, pose, fovDeg, width, height);
        away = glm::length(glm::dvec2(cam.position.x, cam.position.y) - fp.centre);
    }
    if (!(away <= 100.0 * fp.radius + 1e5))
        throw UserError{"camera is " + std::to_string(int(away / 1000)) +
                        " km from the dataset's centre: outside any sensible range"};
    if (const auto ground = dataset.heightAt(pose.lonDeg, pose.latDeg);
        ground && pose.heightMeters <= *ground)
        throw UserError{"camera at " + std::to_string(pose.heightMeters) +
                        " m is below the terrain (" + std::to_string(*ground) + " m) at lat " +
                        std::to_string(pose.latDeg) + ", lon " + std::to_string(pose.lonDeg)};
    return pose;
}

ColorRamp loadColorRamp(const std::string& path, double minHeight, double maxHeight) {
    // A regular file of at most io::kMaxTextInputBytes: never a FIFO or /dev/zero.
    auto text = io::readTextInput(path, "a colour ramp");
    if (!text) throw UserError{text.error()};
    std::string error;
    auto ramp = ColorRamp::parse(text.value(), minHeight, maxHeight, error);
    if (!ramp) throw UserError{path + ": " + error};
    return *ramp;
}

void ShadingFlags::add(CLI::App& cmd) {
    cmd.add_option("--color-ramp", colorRamp, "gdaldem color-relief text file");
    cmd.add_option("--sun-azimuth", sunAzimuth, "degrees clockwise from north")
        ->capture_default_str();
    cmd.add_option("--sun-altitude", sunAltitude, "degrees above the horizon")
        ->capture_default_str();
    cmd.add_flag("--shadows", shadows, "cast shadows (secondary rays)");
}

void ShadingFlags::validate() const {
    if (!(sunAltitude >= 0.0 && sunAltitude <= 90.0))
        throw UserError{"--sun-altitude must be in 0..90 degrees"};
    if (!std::isfinite(sunAzimuth)) throw UserError{"--sun-azimuth must be a finite number"};
}

ShadingOptions ShadingFlags::base(const io::DatasetInfo& info) const {
    ShadingOptions shading;
    shading.minHeight = info.minHeight;
    shading.maxHeight = info.maxHeight;
    if (!colorRamp.empty()) shading.ramp = loadColorRamp(colorRamp, info.minHeight, info.maxHeight);
    shading.sunAzimuthDeg = sunAzimuth;
    shading.sunAltitudeDeg = sunAltitude;
    shading.shadows = shadows;
    return shading;
}

void HazeOption::add(CLI::App& cmd) {
    cmd.add_option("--haze", km,
                   "aerial perspective distance in km (0: off; default: max(250, 4 x the "
                   "dataset's radius))");
}

void HazeOption::validate() const {
    if (km && !(*km >= 0.0 && *km < 1e9))
        throw UserError{"--haze must be a distance in km, 0 (off) or more"};
}

ShadingOptions perspectiveShading(const ShadingFlags& flags, const ImageryOptions& imageryOptions,
                                  const io::Imagery& imagery, const io::Dataset& dataset,
                                  const HazeOption& haze) {
    ShadingOptions shading = flags.base(dataset.info());
    shading.hazeMeters =
        haze.km ? *haze.km * 1000.0 : std::max(250e3, 4.0 * datasetRadiusMeters(dataset));
    imageryOptions.apply(imagery, shading);
    return shading;
}

void orientShading(ShadingOptions& shading, const World& world, const Camera& camera) {
    const glm::dvec3 llh = world.lonLatHeightFromWorld(camera.position);
    const LocalAxes axes = world.axesAt(llh);
    shading.north = axes.north;
    shading.east = axes.east;
    shading.up = axes.up;
    shading.cameraHeightMeters = world.isRound() ? llh.z : 0.0;
}

std::string poseString(const GeodeticPose& p) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.8f,%.8f,%.3f,%.4f,%.4f,%.4f", p.latDeg, p.lonDeg,
                  p.heightMeters, p.headingDeg, p.pitchDeg, p.rollDeg);
    return buf;
}

}  // namespace terracast::app
