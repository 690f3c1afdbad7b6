#include <terracast/core/CameraPlacement.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace terracast {

namespace {

// Heights beyond this are typing errors: the default view of a whole-Earth DEM
// (ETOPO1) sits about 30,000 km up.
constexpr double kMaxHeightMeters = 1e8;

using PoseResult = Result<GeodeticPose>;

/// Empty, or why the angles are out of range.
std::string angleError(double heading, double pitch, double roll) {
    if (!std::isfinite(heading)) return "camera heading must be a finite number";
    if (!(pitch >= -90.0 && pitch <= 90.0))
        return "camera pitch " + std::to_string(pitch) + " must be in -90..90";
    if (!(roll >= -180.0 && roll <= 180.0)) return "camera roll must be in -180..180";
    return {};
}

}  // namespace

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
    const World& world = site.world;
    const HeightField& heights = site.terrain.heights;
    const double w = heights.width() - 1, h = heights.height() - 1;
    std::vector<glm::dvec3> corners;
    const int steps = world.isRound() ? 8 : 1;
    for (int k = 0; k <= steps; ++k) {
        const double f = double(k) / steps;
        for (const glm::dvec2 g : {glm::dvec2(f * w, 0), glm::dvec2(f * w, h), glm::dvec2(0, f * h),
                                   glm::dvec2(w, f * h)})
            for (double gz : {site.minHeight, site.maxHeight})
                corners.push_back(world.worldFromGrid({g.x, g.y, gz}));
    }
    auto fits = [&](double range) {
        orbit.rangeMeters = range;
        const GeodeticPose pose = poseFromOrbit(world, orbit, focusHeightMeters);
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

Result<GeodeticPose> placeCamera(const PlacementSite& site, const CameraSpec& spec, int width,
                                 int height) {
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
        const double focusHeight = orbit.heightMeters
                                       ? *orbit.heightMeters
                                       : surfaceHeightAt(heights, world, orbit.lonDeg, orbit.latDeg)
                                             .value_or(middleHeight);
        if (!std::isfinite(focusHeight) || !(std::abs(focusHeight) < kMaxHeightMeters))
            return PoseResult::failure("look-at height is outside any sensible range");
        if (!(orbit.rangeMeters > 0.0))
            orbit.rangeMeters = fittingRange(site, orbit, focusHeight, fovDeg, width, height);
        if (!(orbit.rangeMeters > 0.0 && orbit.rangeMeters < 1e8))
            return PoseResult::failure("--range must be in (0, 1e8) metres");
        pose = poseFromOrbit(world, orbit, focusHeight);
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
