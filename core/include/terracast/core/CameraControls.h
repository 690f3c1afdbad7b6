#pragma once
// Interactive navigation over a terrain, as the viewer's mouse and keys drive it
// (the controls of Cesium / osgEarth / Google Earth): orbit about a point, grab-pan,
// zoom towards a point, look around, fly. The state is a geodetic pose, so the view
// can always be shown, copied as a --camera argument and saved as a camera file.

#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/World.h>

namespace terracast {

/// Camera navigation in the world frame of `terrain` (World.h, flat or round; heights
/// exaggerated). "Up" and "horizontal" are the local vertical and the plane normal
/// to it (on the round Earth, the ellipsoid normal where the motion happens). Every
/// motion ends with the camera at least `clearanceMeters` above the surface below
/// it (DESIGN.md's triangles; anywhere over the grid, holes excepted) and pitch
/// within ±89.5°, so no control can put the camera inside the terrain or flip it.
class CameraControls {
  public:
    /// `home` is where reset() returns. @attention `terrain` and `world` outlive this.
    CameraControls(const Terrain& terrain, const World& world, const GeodeticPose& home,
                   double fovYDeg);

    const GeodeticPose& pose() const { return _pose; }
    double fovYDeg() const { return _fovYDeg; }
    /// The camera of the current pose for an image of width × height pixels.
    Camera camera(int width, int height) const;

    /// Sets the pose (clamped as every motion is).
    void setPose(const GeodeticPose& pose);
    void setFov(double fovYDeg);
    /// Back to the home pose.
    void reset() { setPose(_home); }
    const GeodeticPose& home() const { return _home; }

    /// Rotates the camera rigidly about world point `pivot` (exaggerated frame):
    /// heading by dHeadingDeg (clockwise seen from above) about the vertical through
    /// the pivot, then pitch by dPitchDeg (positive tilts the view up) about the
    /// camera's horizontal right axis through the pivot. The pivot keeps its place
    /// in the image. A pitch step that would pass ±89.5° is cut short.
    void orbit(glm::dvec3 pivot, double dHeadingDeg, double dPitchDeg);

    /// Grab-pan: translates the camera horizontally so that world point `anchor`
    /// (the surface point grabbed when the drag began) lies on `cursorRay` (the
    /// ray under the cursor now), on the horizontal plane through the anchor. No
    /// move when the ray does not meet that plane in front of the camera.
    void pan(glm::dvec3 anchor, const WorldRay& cursorRay);

    /// Moves the camera along the line to world point `target`, scaling its
    /// distance by `factor` (< 1 towards the target); the target keeps its place
    /// in the image. The distance never drops below 1 m. @attention factor > 0.
    void zoom(glm::dvec3 target, double factor);

    /// Turns the view in place: heading (clockwise) and pitch (positive up), degrees.
    void look(double dHeadingDeg, double dPitchDeg);

    /// Flies for `seconds`: `axes` x along the view direction, y to the right, z up
    /// (the local vertical), each in [-1, 1]. The speed is the height above the terrain
    /// per second (at least 10 m/s), so flying feels the same at 50 m and at 50 km.
    void fly(glm::dvec3 axes, double seconds);

    /// Height of the camera above the surface below it, metres (not exaggerated);
    /// the camera's height above the lowest sample when it is not over the grid.
    double heightAboveTerrainMeters() const;

    static constexpr double kClearanceMeters = 2.0;
    static constexpr double kMaxPitchDeg = 89.5;

  private:
    /// Takes a moved camera (position and axes in the world frame) as the new pose.
    void setFromCamera(const Camera& camera);
    /// Raises the pose above the terrain and limits pitch and height.
    void clamp(GeodeticPose& pose) const;
    /// Surface height (not exaggerated) under a longitude and latitude, or nullopt
    /// off the grid.
    std::optional<double> groundBelow(double lonDeg, double latDeg) const;

    const Terrain& _terrain;
    const World& _world;
    GeodeticPose _home;
    GeodeticPose _pose;
    double _fovYDeg;
    double _maxHeightMeters;
};

}  // namespace terracast
