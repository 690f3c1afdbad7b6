#include "Options.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <terracast/io/CameraFile.h>
#include <terracast/io/InputFile.h>
#include <terracast/io/InputPaths.h>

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
                   "DEM files forming one dataset (GeoTIFF, .hgt, .hgt.zip, DTED, VRT, GDAL "
                   "virtual paths such as /vsizip/A.zip/N00E011.hgt or /vsicurl/URL, ...); a "
                   "directory stands for its raster files, a quoted pattern ('tiles/*.hgt') "
                   "for the files it matches");
    cmd.add_option("--file-list", fileList,
                   "a text file naming DEM inputs, one per line (blank lines and # comments "
                   "ignored, relative paths relative to the list), after any given above");
    cmd.add_flag("--allow-sparse-mosaic", allowSparseMosaic,
                 "build a mosaic of far-apart files (under 10 % of its extent covered) instead "
                 "of refusing it");
    cmd.add_option("--cache-dir", cacheDir,
                   "cache directory (default $XDG_CACHE_HOME/terracast or ~/.cache/terracast)");
    cmd.add_flag("--no-cache", noCache, "work in memory, write no cache file");
    cmd.add_flag("--fill-voids{100}", fillVoidsCells,
                 "fill voids from the valid samples around them (GDAL FillNodata, as "
                 "gdal_fillnodata), searching up to 100 cells, or --fill-voids=N cells; the "
                 "filled dataset gets its own cache");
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
    options.fillVoidsCells = fillVoidsCells;
    options.pyramidTileLog2 = int(std::lround(std::log2(pyramidTile)));
    options.warn = [](const std::string& m) { warn(m); };
    options.allowSparseMosaic = allowSparseMosaic;
    if (files.empty() && fileList.empty())
        throw UserError{"no DEM files given: name them, a directory of them, or --file-list FILE"};
    auto dataset = io::Dataset::open(orUserError(io::expandInputs(files, fileList)), options);
    if (!dataset) throw UserError{dataset.error()};
    return std::move(dataset).value();
}

void ImageryFlags::add(CLI::App& cmd) {
    cmd.add_option("--imagery", files,
                   "imagery draped over the terrain: any GDAL raster (GeoTIFF, JPEG/PNG with a "
                   "world file, ...); several files mosaic, later ones on top");
    cmd.add_option("--imagery-bands", bandFiles,
                   "single-band files of one grid shown as R G B (e.g. Landsat's B4 B3 B2), or "
                   "1 file as grey; on top of --imagery");
    cmd.add_option("--bands", bands,
                   "imagery bands to show: R,G,B (e.g. 3,2,1 for Landsat), R,G,B,A, GREY or "
                   "GREY,A, the last of 2 or 4 an alpha band (default: the RGB(A) bands, "
                   "else 1,2,3)");
    cmd.add_option("--shade-imagery", imageryShade,
                   "how much hillshade and shadows darken the imagery: 0 (its own colours) .. 1")
        ->check(CLI::Range(0.0, 1.0))
        ->capture_default_str();
}

io::DrapedImagery ImageryFlags::load(const io::Dataset& dataset) const {
    if (files.empty() && bandFiles.empty()) return io::DrapedImagery();
    if (files.empty() && !bands.empty())
        throw UserError{"--bands '" + bands +
                        "' chooses the bands of --imagery files; --imagery-bands takes its "
                        "files in R G B order"};
    io::ImageryLoadOptions options;
    if (!bands.empty())
        for (double b : parseNumbers(bands, "--bands")) {
            if (b != std::floor(b) || b < 1 || b > 65535)
                throw UserError{"--bands '" + bands + "': band numbers start at 1"};
            options.bands.push_back(int(b));
        }
    options.useCache = !dataset.info().cachePath.empty();
    options.cacheWritable = dataset.info().cacheWritable;
    options.warn = [](const std::string& m) { warn(m); };
    std::vector<io::ImagerySource> sources;
    for (const auto& file : files) sources.push_back(io::ImagerySource{{file}, false});
    if (!bandFiles.empty()) sources.push_back(io::ImagerySource{bandFiles, true});
    auto imagery = io::DrapedImagery::load(sources, dataset, options);
    if (!imagery) throw UserError{imagery.error()};
    return std::move(imagery).value();
}

void ImageryFlags::apply(const io::DrapedImagery& imagery, ShadingOptions& shading) const {
    shading.imageryLayers = imagery.layers();
    shading.imageryShade = imageryShade;
}

void printImageryStats(const io::DrapedImagery& imagery) {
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
    cmd.add_option("--range", rangeMeters, "orbit: distance from the focus in metres");
    cmd.add_option("--heading", headingDeg, "orbit: heading in degrees clockwise from north");
    cmd.add_option("--pitch", pitchDeg, "orbit: pitch in degrees (negative looks down)");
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
    if (!lookAt.empty() || rangeMeters) {
        OrbitPose orbit;
        orbit.headingDeg = headingDeg;
        orbit.pitchDeg = pitchDeg;
        orbit.rangeMeters = rangeMeters.value_or(0.0);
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
        if (rangeMeters && !(*rangeMeters > 0.0)) throw UserError{"--range must be positive"};
        spec.orbit = orbit;
        return spec;
    }
    if (headingDeg != 0.0 || pitchDeg != -35.0) {
        OrbitPose orbit;
        orbit.headingDeg = headingDeg;
        orbit.pitchDeg = pitchDeg;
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

double datasetRadiusMeters(const io::Dataset& dataset) {
    return gridFootprint(dataset.heights().width(), dataset.heights().height(),
                         dataset.gridFrame(1.0))
        .radiusMeters;
}

GeodeticPose resolvePose(const io::Dataset& dataset, const Terrain& terrain, const World& world,
                         const CameraSpec& spec, int width, int height) {
    const io::DatasetInfo& info = dataset.info();
    std::string note;
    GeodeticPose pose = orUserError(
        placeCamera({terrain, world, info.minHeight, info.maxHeight}, spec, width, height, &note));
    if (!note.empty()) warn(note);
    return pose;
}

Camera resolveCamera(const io::Dataset& dataset, const Terrain& terrain, const World& world,
                     const CameraSpec& spec, int width, int height) {
    const GeodeticPose pose = resolvePose(dataset, terrain, world, spec, width, height);
    return cameraFromPose(world, pose, spec.fovDeg, width, height);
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
    cmd.add_option("--sun-azimuth", sunAzimuthDeg, "degrees clockwise from north")
        ->capture_default_str();
    cmd.add_option("--sun-altitude", sunAltitudeDeg, "degrees above the horizon")
        ->capture_default_str();
    cmd.add_flag("--shadows", shadows, "cast shadows (secondary rays)");
    cmd.add_flag("--flat-shading", flatShading,
                 "shade each triangle with its own normal (the exact facets) instead of the "
                 "smooth surface normal (the default)");
}

void ShadingFlags::validate() const {
    if (!(sunAltitudeDeg >= 0.0 && sunAltitudeDeg <= 90.0))
        throw UserError{"--sun-altitude must be in 0..90 degrees"};
    if (!std::isfinite(sunAzimuthDeg)) throw UserError{"--sun-azimuth must be a finite number"};
}

ShadingOptions ShadingFlags::base(const io::DatasetInfo& info) const {
    ShadingOptions shading;
    shading.minHeight = info.minHeight;
    shading.maxHeight = info.maxHeight;
    if (!colorRamp.empty()) shading.ramp = loadColorRamp(colorRamp, info.minHeight, info.maxHeight);
    shading.sunAzimuthDeg = sunAzimuthDeg;
    shading.sunAltitudeDeg = sunAltitudeDeg;
    shading.shadows = shadows;
    shading.flatShading = flatShading;
    return shading;
}

void HazeOption::add(CLI::App& cmd) {
    cmd.add_option("--haze", distanceKm,
                   "aerial perspective distance in km (0: off; default: max(250, 4 x the "
                   "dataset's radius))");
}

void HazeOption::validate() const {
    if (distanceKm && !(*distanceKm >= 0.0 && *distanceKm < 1e9))
        throw UserError{"--haze must be a distance in km, 0 (off) or more"};
}

ShadingOptions perspectiveShading(const ShadingFlags& flags, const ImageryFlags& imageryFlags,
                                  const io::DrapedImagery& imagery, const io::Dataset& dataset,
                                  const HazeOption& haze) {
    ShadingOptions shading = flags.base(dataset.info());
    shading.hazeMeters = haze.distanceKm ? *haze.distanceKm * 1000.0
                                         : std::max(250e3, 4.0 * datasetRadiusMeters(dataset));
    imageryFlags.apply(imagery, shading);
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

void CameraFileOption::add(CLI::App& cmd) {
    cmd.add_option("--camera-file", path,
                   "reproduce a view: a view.camera.json of render --georef, or an image "
                   "terracast rendered (pose, fov, size, exaggeration; --fov/--size/"
                   "--exaggeration override)");
}

std::optional<CameraSpec> CameraFileOption::apply(const CLI::App& cmd, ViewOptions& view) const {
    if (path.empty()) return std::nullopt;
    for (const char* other : {"--camera", "--look-at", "--range", "--heading", "--pitch"})
        if (cmd.count(other) > 0)
            throw UserError{std::string("--camera-file and ") + other +
                            " both place the camera: give one"};
    const io::CameraRecord r = orUserError(io::readCameraFile(path));
    if (cmd.count("--fov") == 0) view.fovDeg = r.fovDeg;
    if (cmd.count("--exaggeration") == 0) view.exaggeration = r.exaggeration;
    if (r.earth) {
        if (cmd.count("--earth") == 0) view.earth.earth = r.earth->round ? "round" : "flat";
        if (cmd.count("--refraction") == 0) view.earth.refraction = r.earth->refraction;
    }
    if (cmd.count("--size") == 0 && r.width > 0 && r.height > 0)
        view.size = std::to_string(r.width) + "x" + std::to_string(r.height);
    CameraSpec spec;
    spec.pose = r.pose;
    spec.fovDeg = view.fovDeg;
    return spec;
}

TraversalMode parseMode(const std::string& name) {
    if (const auto mode = parseTraversalMode(name)) return *mode;
    throw UserError{"--traversal '" + name + "': expected grid, pyramid, raster or raster+pyramid"};
}

gpu::BoxChoice parseBoxes(const std::string& text) {
    if (text == "auto") return {};
    const auto v = parseNumbers(text, "--boxes");
    if (v.size() != 1 || v[0] < 0 || v[0] > 30 || v[0] != double(int(v[0])))
        throw UserError{"--boxes '" + text + "': expected auto or a pyramid level 0..30"};
    return {false, int(v[0])};
}

FrameLoop openFrameLoop(const Terrain& terrain, TraversalMode mode, const gpu::BoxChoice& boxes) {
    return gpu::openFrameLoop(terrain, mode, boxes, [](const std::string& m) { warn(m); });
}

}  // namespace terracast::app
