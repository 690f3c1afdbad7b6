#include <terracast/core/CameraPlacement.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <terracast/core/Wgs84.h>

namespace terracast {

namespace {

// Heights beyond this are typing errors: the default view of a whole-Earth DEM
// (ETOPO1) sits about 30,000 km up.
constexpr double kMaxHeightMeters = 1e8;

// How far (cells) a focus over a hole looks for the nearest valid surface.
constexpr int kNearestSurfaceCells = 4096;

using PoseResult = Result<GeodeticPose>;

/// Empty, or why the angles are out of range.
std::string angleError(double heading, double pitch, double roll) {
    if (!std::isfinite(heading)) return "camera heading must be a finite number";
    if (!(pitch >= -90.0 && pitch <= 90.0))
        return "camera pitch " + std::to_string(pitch) + " must be in -90..90";
    if (!(roll >= -180.0 && roll <= 180.0)) return "camera roll must be in -180..180";
    return {};
}

/// The largest chord (metres) between the grid's centre and its border, on the
/// ellipsoid (height 0): how much of the Earth a round-Earth dataset covers.
double largestBorderChord(const World& world, const HeightField& heights) {
    const double w = heights.width() - 1, h = heights.height() - 1;
    const glm::dvec3 centre = world.worldFromGrid({0.5 * w, 0.5 * h, 0.0});
    double chord = 0;
    constexpr int kSteps = 16;
    for (int k = 0; k <= kSteps; ++k) {
        const double f = double(k) / kSteps;
        for (const glm::dvec2 g : {glm::dvec2(f * w, 0), glm::dvec2(f * w, h), glm::dvec2(0, f * h),
                                   glm::dvec2(w, f * h)})
            chord = std::max(chord, glm::length(world.worldFromGrid({g.x, g.y, 0.0}) - centre));
    }
    return chord;
}

/// The orbit range at which the whole Earth's disc, seen straight down from above
/// a focus at `focusHeightMeters`, fills 90 % of the image's shorter side: the
/// disc's angular radius asin(R / D) is 0.9 of the narrower half field of view.
double globeRange(double focusHeightMeters, double fovDeg, int width, int height) {
    const double tanHalfY = std::tan(glm::radians(fovDeg) / 2);
    const double tanHalfX = tanHalfY * double(width) / double(std::max(1, height));
    const double halfFov = std::atan(std::min(tanHalfX, tanHalfY));
    const double fromCentre = wgs84::kSemiMajorMeters / std::sin(0.9 * halfFov);
    return fromCentre - (wgs84::kSemiMajorMeters + focusHeightMeters);
}

/// World points that bound the dataset's data: the boxes of the coarsest pyramid
/// level with at least 16 boxes a side (or level 0) that hold data, each at its own
/// height range, so a fit frames the data, not the grid's bounding box (a mosaic
/// with missing tiles, a DEM with wide empty margins). On the round Earth each box
/// is sampled at its corners, edge midpoints and centre to bound its curvature.
std::vector<glm::dvec3> dataPoints(const PlacementSite& site) {
    const World& world = site.world;
    const HeightField& heights = site.terrain.heights;
    const MinMaxPyramid& pyramid = site.terrain.pyramid;
    const double w = heights.width() - 1, h = heights.height() - 1;
    int level = 0;
    while (level < pyramid.topLevel() && pyramid.nodesX(level + 1) >= 16 &&
           pyramid.nodesY(level + 1) >= 16)
        ++level;
    const int per = 1 << pyramid.layout().cellLog2(level);
    const int steps = world.isRound() ? 2 : 1;
    std::vector<glm::dvec3> corners;
    for (int y = 0; y < pyramid.nodesY(level); ++y)
        for (int x = 0; x < pyramid.nodesX(level); ++x) {
            const MinMax& box = pyramid.node(level, x, y);
            if (box.empty()) continue;
            const double i0 = double(x) * per, j0 = double(y) * per;
            const double i1 = std::min(w, i0 + per), j1 = std::min(h, j0 + per);
            for (int a = 0; a <= steps; ++a)
                for (int b = 0; b <= steps; ++b)
                    for (double gz : {double(box.min), double(box.max)})
                        corners.push_back(world.worldFromGrid(
                            {i0 + (i1 - i0) * a / steps, j0 + (j1 - j0) * b / steps, gz}));
        }
    if (corners.empty())  // no valid sample at all: frame the grid at the site's heights
        for (const glm::dvec2 g : {glm::dvec2(0, 0), glm::dvec2(w, 0), glm::dvec2(0, h),
                                   glm::dvec2(w, h)})
            for (double gz : {site.minHeight, site.maxHeight})
                corners.push_back(world.worldFromGrid({g.x, g.y, gz}));
    return corners;
}

/// Where `points` lie in the image of `cam`: the smallest and largest of their
/// vertical image coordinates over the half field of view (-1 bottom, 1 top),
/// and whether every one is in front of the camera and inside 95 % of the frame.
struct Framing {
    double bottom = 0, top = 0;
    bool fits = false;
};
Framing framing(const std::vector<glm::dvec3>& points, const Camera& cam) {
    const double ty = cam.tanHalfFovY(), tx = ty * cam.aspect();
    Framing f{1e300, -1e300, true};
    for (const glm::dvec3& c : points) {
        const glm::dvec3 v = c - cam.position;
        const double z = glm::dot(v, cam.forward);
        if (z <= 0.0) return {0, 0, false};
        const double sy = glm::dot(v, cam.up) / (ty * z);
        f.bottom = std::min(f.bottom, sy);
        f.top = std::max(f.top, sy);
        if (std::abs(glm::dot(v, cam.right)) > 0.95 * tx * z || std::abs(sy) > 0.95)
            f.fits = false;
    }
    return f;
}

double fitRange(const PlacementSite& site, const std::vector<glm::dvec3>& corners,
                OrbitPose orbit, double focusHeightMeters, double fovDeg, int width, int height) {
    const World& world = site.world;
    const HeightField& heights = site.terrain.heights;
    auto fits = [&](double range) {
        orbit.rangeMeters = range;
        const GeodeticPose pose = poseFromOrbit(world, orbit, focusHeightMeters);
        return framing(corners, cameraFromPose(world, pose, fovDeg, width, height)).fits;
    };
    const double radius =
        gridFootprint(heights.width(), heights.height(), world.mapFrame()).radiusMeters;
    double lo = 0.01 * radius, hi = 1000.0 * radius;
    if (!fits(hi)) return 1.5 * radius / std::tan(glm::radians(fovDeg) / 2);
    for (int k = 0; k < 60; ++k) {
        const double mid = std::sqrt(lo * hi);
        (fits(mid) ? hi : lo) = mid;
    }
    return hi;
}

}  // namespace

OrbitPose slideToFit(const PlacementSite& site, OrbitPose orbit, double focusHeightMeters,
                     double fovDeg, int width, int height, double radiusMeters) {
    const World& world = site.world;
    const std::vector<glm::dvec3> points = dataPoints(site);
    const glm::dvec3 llh(orbit.lonDeg, orbit.latDeg, focusHeightMeters);
    const glm::dvec3 centre = world.worldFromLonLatHeight(llh);
    const LocalAxes axes = world.axesAt(llh);
    const double heading = glm::radians(orbit.headingDeg);
    const glm::dvec3 along = std::cos(heading) * axes.north + std::sin(heading) * axes.east;
    // The focus slid by s metres along the heading, at its fitting range, and how
    // far above the image's middle the data's vertical extent is centred there.
    auto slid = [&](double s, double& offCentre) {
        OrbitPose o = orbit;
        const glm::dvec3 at = world.lonLatHeightFromWorld(centre + s * along);
        o.lonDeg = at.x;
        o.latDeg = at.y;
        o.rangeMeters = fitRange(site, points, o, focusHeightMeters, fovDeg, width, height);
        const Camera cam = cameraFromPose(world, poseFromOrbit(world, o, focusHeightMeters),
                                          fovDeg, width, height);
        const Framing f = framing(points, cam);
        offCentre = f.fits ? 0.5 * (f.top + f.bottom) : std::nan("");
        return o;
    };
    // Sliding the focus forward moves the data down the image: bisect on the
    // data's vertical centre within ±r; the grid's centre stays unless a slide
    // centres it better.
    double c0 = 0, cLo = 0, cHi = 0;
    const OrbitPose atCentre = slid(0.0, c0);
    double lo = -radiusMeters, hi = radiusMeters;
    slid(lo, cLo);
    slid(hi, cHi);
    if (!(std::isfinite(c0) && std::isfinite(cLo) && std::isfinite(cHi)) || cLo * cHi > 0.0)
        return atCentre;
    if (cLo > 0.0) std::swap(lo, hi);  // from here c(lo) <= 0 <= c(hi)
    OrbitPose best = atCentre;
    double bestOff = std::abs(c0);
    for (int k = 0; k < 30; ++k) {
        const double mid = 0.5 * (lo + hi);
        double c = 0;
        const OrbitPose o = slid(mid, c);
        if (!std::isfinite(c)) break;
        if (std::abs(c) < bestOff) best = o, bestOff = std::abs(c);
        (c <= 0.0 ? lo : hi) = mid;
    }
    return best;
}

Footprint gridFootprint(int width, int height, const GridFrame& frame) {
    const double w = width - 1, h = height - 1;
    const glm::dvec3 c = frame.worldFromGrid({0.5 * w, 0.5 * h, 0.0});
    double r = 0;
    for (glm::dvec2 g : {glm::dvec2(0, 0), glm::dvec2(w, 0), glm::dvec2(0, h), glm::dvec2(w, h)}) {
        const glm::dvec3 p = frame.worldFromGrid({g.x, g.y, 0.0});
        r = std::max(r, glm::length(glm::dvec2(p.x - c.x, p.y - c.y)));
    }
    return {{c.x, c.y}, r};
}

double fittingRange(const PlacementSite& site, OrbitPose orbit, double focusHeightMeters,
                    double fovDeg, int width, int height) {
    return fitRange(site, dataPoints(site), orbit, focusHeightMeters, fovDeg, width, height);
}

Result<GeodeticPose> placeCamera(const PlacementSite& site, const CameraSpec& spec, int width,
                                 int height, std::string* note) {
    const World& world = site.world;
    const HeightField& heights = site.terrain.heights;
    const double fovDeg = spec.fovDeg;
    const double exaggeration = world.exaggeration();
    if (!(fovDeg >= 0.1 && fovDeg <= 170.0))
        return PoseResult::failure("--fov " + std::to_string(fovDeg) +
                                   ": must be in 0.1..170 degrees");
    if (!(std::isfinite(exaggeration) && exaggeration > 0.0 && exaggeration <= 1000.0))
        return PoseResult::failure("--exaggeration must be in (0, 1000]");
    const GeoReference& geo = world.geo();
    const bool geographic = geo.isGeographic();
    auto latLonError = [&](double lat, double lon, const std::string& what) -> std::string {
        if (!std::isfinite(lat) || !std::isfinite(lon))
            return what + ": latitude and longitude must be finite numbers";
        if (geographic && (lat < -90.0 || lat > 90.0 || lon < -540.0 || lon > 540.0))
            return what + ": latitude must be in -90..90 and longitude in -180..180";
        return {};
    };
    const Footprint fp = gridFootprint(heights.width(), heights.height(), world.mapFrame());
    const double middleHeight = 0.5 * (site.minHeight + site.maxHeight);

    GeodeticPose pose;
    if (spec.pose) {
        pose = *spec.pose;
        if (auto e = latLonError(pose.latDeg, pose.lonDeg, "camera"); !e.empty())
            return PoseResult::failure(e);
        if (auto e = angleError(pose.headingDeg, pose.pitchDeg, pose.rollDeg); !e.empty())
            return PoseResult::failure(e);
        if (!(std::abs(pose.heightMeters) < kMaxHeightMeters))
            return PoseResult::failure("camera height " + std::to_string(pose.heightMeters) +
                                       " m is outside any sensible range (|height| < 100,000 km)");
    } else {
        OrbitPose orbit;
        if (spec.orbit)
            orbit = *spec.orbit;
        else
            orbit.rangeMeters = 0.0;
        if (auto e = angleError(orbit.headingDeg, orbit.pitchDeg, 0.0); !e.empty())
            return PoseResult::failure(e);
        if (std::isnan(orbit.latDeg) || !spec.orbit) {
            // The dataset's centre, at its middle height.
            const glm::dvec3 llh = geo.lonLatHeightFromWorld({fp.centre.x, fp.centre.y, 0.0});
            orbit.lonDeg = llh.x;
            orbit.latDeg = llh.y;
            if (!orbit.heightMeters) orbit.heightMeters = middleHeight;
        }
        if (auto e = latLonError(orbit.latDeg, orbit.lonDeg, "look-at"); !e.empty())
            return PoseResult::failure(e);
        double focusHeight = middleHeight;
        if (orbit.heightMeters) {
            focusHeight = *orbit.heightMeters;
        } else if (const auto ground =
                       surfaceHeightAt(heights, world, orbit.lonDeg, orbit.latDeg)) {
            focusHeight = *ground;
        } else if (const auto nearest = nearestSurfaceAt(heights, world, orbit.lonDeg,
                                                         orbit.latDeg, kNearestSurfaceCells)) {
            // A focus over a hole: the nearest valid surface, not a guess.
            focusHeight = nearest->height;
            if (note) {
                char text[256];
                std::snprintf(text, sizeof text,
                              "look-at %.6f,%.6f is over a hole in the DEM: focusing at the "
                              "height of the nearest valid surface, %.0f m away (%.1f m)",
                              orbit.latDeg, orbit.lonDeg, nearest->meters, nearest->height);
                *note = text;
            }
        }
        if (!std::isfinite(focusHeight) || !(std::abs(focusHeight) < kMaxHeightMeters))
            return PoseResult::failure("look-at height is outside any sensible range");
        // The default view of a dataset that spans more than a quarter of the Earth
        // (a chord of one radius is 60° of arc) is the globe from straight above:
        // an oblique orbit that fits it would look at it from the far side of space.
        const bool globeView = !spec.orbit && world.isRound() &&
                               largestBorderChord(world, heights) > wgs84::kSemiMajorMeters;
        if (globeView) {
            orbit.pitchDeg = -90.0;
            orbit.rangeMeters = globeRange(focusHeight, fovDeg, width, height);
        }
        const bool defaultFocus = std::isnan(orbit.latDeg) || !spec.orbit;
        if (!(orbit.rangeMeters > 0.0) && defaultFocus && !globeView)
            orbit = slideToFit(site, orbit, focusHeight, fovDeg, width, height, fp.radiusMeters);
        if (!(orbit.rangeMeters > 0.0))
            orbit.rangeMeters = fittingRange(site, orbit, focusHeight, fovDeg, width, height);
        if (!(orbit.rangeMeters > 0.0 && orbit.rangeMeters < 1e8))
            return PoseResult::failure("--range must be in (0, 1e8) metres");
        pose = poseFromOrbit(world, orbit, focusHeight);
        if (!spec.orbit && !latLonError(pose.latDeg, pose.lonDeg, "camera").empty()) {
            // On the flat map of a geographic DEM reaching the poles the default
            // oblique orbit would put the camera past a pole, where no written
            // camera reads back: look straight down at the centre instead.
            orbit.pitchDeg = -90.0;
            orbit.rangeMeters = fittingRange(site, orbit, focusHeight, fovDeg, width, height);
            pose = poseFromOrbit(world, orbit, focusHeight);
        }
        // Every pose this returns reads back (a camera file, a KML view).
        if (auto e = latLonError(pose.latDeg, pose.lonDeg, "camera"); !e.empty())
            return PoseResult::failure(
                "this orbit puts the camera at latitude " + std::to_string(pose.latDeg) +
                ", past a pole of the flat map: choose a smaller --range or a steeper --pitch");
        if (!(std::abs(pose.heightMeters) < kMaxHeightMeters))
            return PoseResult::failure(
                "camera height is outside any sensible range (|height| < 100,000 km)");
    }

    // How far the camera is from the dataset, horizontally: on the round Earth the
    // chord between the grid's centre and the camera's nadir on the ellipsoid.
    double away = 0;
    if (world.isRound()) {
        const glm::dvec3 centre =
            world.worldFromGrid({0.5 * (heights.width() - 1), 0.5 * (heights.height() - 1), 0.0});
        away = glm::length(world.worldFromLonLatHeight({pose.lonDeg, pose.latDeg, 0.0}) - centre);
    } else {
        const Camera cam = cameraFromPose(world, pose, fovDeg, width, height);
        away = glm::length(glm::dvec2(cam.position.x, cam.position.y) - fp.centre);
    }
    if (!(away <= 100.0 * fp.radiusMeters + 1e5))
        return PoseResult::failure("camera is " + std::to_string(int(away / 1000)) +
                                   " km from the dataset's centre: outside any sensible range");
    if (const auto ground = surfaceHeightAt(heights, world, pose.lonDeg, pose.latDeg);
        ground && pose.heightMeters <= *ground)
        return PoseResult::failure("camera at " + std::to_string(pose.heightMeters) +
                                   " m is below the terrain (" + std::to_string(*ground) +
                                   " m) at lat " + std::to_string(pose.latDeg) + ", lon " +
                                   std::to_string(pose.lonDeg));
    return pose;
}

}  // namespace terracast
