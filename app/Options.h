#pragma once
// Command-line options shared by the subcommands, and their validation.

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/CameraPlacement.h>
#include <terracast/core/FrameLoop.h>
#include <terracast/core/RayCaster.h>
#include <terracast/core/Shading.h>
#include <terracast/gpu/FramePipeline.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/DrapedImagery.h>

namespace terracast::app {

/// Thrown inside the app (never across a library API) for a user-facing error;
/// main prints "terracast: error: <message>" and exits 1.
struct UserError {
    std::string message;
};

/// The DEM inputs (files, directories, quoted globs, --file-list), --allow-sparse-mosaic,
/// --cache-dir / --no-cache / --tile-size.
struct DatasetOptions {
    std::vector<std::string> files;  ///< as given; io::expandInputs turns them into files
    std::string fileList;
    bool allowSparseMosaic = false;
    std::string cacheDir;
    bool noCache = false;
    double fillVoidsCells = 0;  ///< --fill-voids: search distance, cells; 0 off
    int pyramidTile = 1 << kDefaultPyramidTileLog2;

    void add(CLI::App& cmd);
    /// Expands the inputs and opens the dataset, or throws UserError with io's message.
    io::Dataset open() const;
};

/// The value of `result`, or a UserError with its message: where a library's
/// failure value becomes the command's one error line.
template <typename T>
T orUserError(Result<T> result) {
    if (!result) throw UserError{result.error()};
    return std::move(result).value();
}
inline void orUserError(const Status& status) {
    if (!status) throw UserError{status.error()};
}

/// The camera for `spec` over `dataset` as seen in `terrain`'s `world`: placeCamera
/// (CameraPlacement.h) and cameraFromPose. Throws UserError.
Camera resolveCamera(const io::Dataset& dataset, const Terrain& terrain, const World& world,
                     const CameraSpec& spec, int width, int height);

/// The geodetic pose resolveCamera turns into its camera: what camera files record,
/// so that a view can be reproduced exactly. Throws UserError.
GeodeticPose resolvePose(const io::Dataset& dataset, const Terrain& terrain, const World& world,
                         const CameraSpec& spec, int width, int height);

/// Half the diagonal of the dataset's footprint in the world frame (metres).
double datasetRadiusMeters(const io::Dataset& dataset);

/// --earth / --refraction: the Earth model of a view.
struct EarthOptions {
    std::string earth = "round";  ///< round | flat
    double refraction = 0.13;     ///< k (round only)

    void add(CLI::App& cmd);
    /// The model, validated (throws UserError).
    EarthModel model() const;
};

/// --camera / --look-at / --range / --heading / --pitch / --fov / --size / --exaggeration,
/// and the Earth model.
struct ViewOptions {
    std::string camera;                 ///< LAT,LON,HEIGHT,HEADING,PITCH[,ROLL]
    std::string lookAt;                 ///< LAT,LON[,HEIGHT]
    std::optional<double> rangeMeters;  ///< orbit: distance from the focus
    double headingDeg = 0;              ///< orbit: clockwise from true north
    double pitchDeg = -35;              ///< orbit: 0 level, -90 straight down
    double fovDeg = 45;
    std::string size = "1280x720";
    double exaggeration = 1;
    EarthOptions earth;

    void add(CLI::App& cmd);
    /// Width and height from --size, validated.
    std::pair<int, int> imageSize() const;
    /// The camera these options describe.
    CameraSpec spec() const;
    /// The terrain of the dataset for these options' exaggeration and Earth model.
    Terrain terrain(const io::Dataset& dataset) const;
};

/// --imagery FILE... / --imagery-bands R G B / --bands / --shade-imagery: imagery
/// draped over the DEM, shared by the commands that shade terrain (render, ortho, and
/// the viewer).
struct ImageryFlags {
    std::vector<std::string> files;
    /// Single-band files of one grid composed as R, G, B (or 1 as grey), drawn on top
    /// of `files`.
    std::vector<std::string> bandFiles;
    std::string bands;          ///< "3,2,1"; empty: automatic (see io::ImageryLoadOptions)
    double imageryShade = 0.5;  ///< 0: the imagery's own colours .. 1: shaded like the tint

    void add(CLI::App& cmd);
    /// Warps and caches the imagery over `dataset` (cache beside the DEM's), or
    /// throws UserError naming the file. Empty when no --imagery or --imagery-bands
    /// was given.
    io::DrapedImagery load(const io::Dataset& dataset) const;
    /// Hands the layers and --shade-imagery to the shading.
    void apply(const io::DrapedImagery& imagery, ShadingOptions& shading) const;
};

/// One stderr line per imagery source: grid, bands, stretch, cache; then the time.
void printImageryStats(const io::DrapedImagery& imagery);

/// Comma-separated numbers ("45.9,6.8,4000"), throws UserError naming the option.
std::vector<double> parseNumbers(const std::string& text, const std::string& option);
void warn(const std::string& message);

/// A --color-ramp file (gdaldem color-relief text) for heights in [minHeight, maxHeight];
/// throws UserError naming the file.
ColorRamp loadColorRamp(const std::string& path, double minHeight, double maxHeight);

/// --color-ramp / --sun-azimuth / --sun-altitude / --shadows / --flat-shading, shared by
/// render, ortho and the viewer.
struct ShadingFlags {
    std::string colorRamp;       ///< gdaldem color-relief text file; empty: the built-in tint
    double sunAzimuthDeg = 315;  ///< clockwise from north, as gdaldem
    double sunAltitudeDeg = 45;  ///< above the horizon, 0..90
    bool shadows = false;
    bool flatShading = false;  ///< each triangle's own normal instead of the smooth one

    void add(CLI::App& cmd);
    /// Throws UserError for an altitude outside 0..90 degrees or a non-finite azimuth.
    void validate() const;
    /// The shading for the dataset: its height range, the tint or ramp, the sun,
    /// shadows. Throws UserError for a bad ramp file.
    ShadingOptions base(const io::DatasetInfo& info) const;
};

/// --haze, shared by the perspective views (render and the viewer).
struct HazeOption {
    std::optional<double> distanceKm;  ///< default: max(250 km, 4 × the dataset's radius); 0: none

    void add(CLI::App& cmd);
    /// Throws UserError for a negative or absurd distance.
    void validate() const;
};

/// The shading of a perspective view of `dataset` that does not depend on where the
/// camera is: `flags`' tint or ramp (the ramp file is read here), sun and shadows;
/// aerial perspective over `haze`; the imagery layers. Throws UserError for a bad
/// ramp file. Compute it once per view settings, then orientShading per camera.
ShadingOptions perspectiveShading(const ShadingFlags& flags, const ImageryFlags& imageryFlags,
                                  const io::DrapedImagery& imagery, const io::Dataset& dataset,
                                  const HazeOption& haze);

/// Sets true north, east and up (for the sun and the sky) and the height at
/// `camera`'s position.
void orientShading(ShadingOptions& shading, const World& world, const Camera& camera);

/// A pose as the --camera value: "LAT,LON,HEIGHT,HEADING,PITCH,ROLL".
std::string poseString(const GeodeticPose& pose);

/// The --camera-file option of render, pick and view.
struct CameraFileOption {
    std::string path;

    void add(CLI::App& cmd);
    /// With a file (io::readCameraFile): its camera, and `view`'s --fov, --size,
    /// --exaggeration, --earth and --refraction set from it unless given on the
    /// command line; nullopt without a file. Throws UserError when combined with
    /// another way of placing the camera.
    std::optional<CameraSpec> apply(const CLI::App& cmd, ViewOptions& view) const;
};

/// --traversal NAME; throws UserError for an unknown mode.
TraversalMode parseMode(const std::string& name);
/// --boxes LEVEL or auto; throws UserError.
gpu::BoxChoice parseBoxes(const std::string& text);
/// gpu::openFrameLoop with the app's warnings on stderr.
FrameLoop openFrameLoop(const Terrain& terrain, TraversalMode mode, const gpu::BoxChoice& boxes);

}  // namespace terracast::app
