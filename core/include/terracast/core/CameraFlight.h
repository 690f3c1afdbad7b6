#pragma once
// The viewer's fly-to: an animated camera flight from the current pose to a view of
// a typed coordinate. Pure: the viewer asks for the pose at each frame's time.

#include <terracast/core/Camera.h>
#include <terracast/core/World.h>

namespace terracast {

/// A flight between two geodetic poses, eased in and out (smoothstep), rising in the
/// middle so that the view overlooks the way, turning the short way round.
struct CameraFlight {
    GeodeticPose from;
    GeodeticPose to;
    double seconds = 1;  ///< duration, 1..4 s for between()

    /// A flight from `from` to `to` whose duration grows with the hop in degrees of
    /// latitude and longitude: 1 s for none, at most 4 s.
    static CameraFlight between(const GeodeticPose& from, const GeodeticPose& to);

    /// The flight to a view of (latDeg, lonDeg), whose surface is at
    /// groundHeightMeters: an orbit view of the point keeping `from`'s heading, at
    /// least 30° down, from twice `heightAboveTerrainMeters` away (clamped to
    /// 500 m .. 50 km).
    static CameraFlight towards(const World& world, const GeodeticPose& from, double latDeg,
                                double lonDeg, double groundHeightMeters,
                                double heightAboveTerrainMeters);

    /// The pose `elapsedSeconds` after the start; `to` exactly once arrived.
    GeodeticPose at(double elapsedSeconds) const;
    /// True once `elapsedSeconds` reaches the duration.
    bool arrived(double elapsedSeconds) const;
};

}  // namespace terracast
