#pragma once
// Coordinates as a GIS user types and reads them: decimal degrees, DMS, UTM/UPS and
// MGRS, parsed and formatted by GeographicLib (GeoCoords), on WGS84.

#include <string>

#include <terracast/core/Result.h>

namespace terracast {

/// A WGS84 position in degrees.
struct LatLon {
    double latDeg = 0;
    double lonDeg = 0;
};

/// Parses a position typed by a user (the viewer's fly-to box):
///   decimal degrees, latitude first: "45.83 6.86", "45.83, 6.86", "-8.01 -34.85"
///   DMS with hemispheres, either order: "45°49'48\"N 6°51'36\"E", "45d49'48N 6d51'36E"
///   UTM/UPS: "32T 333000 5077000" (zone and MGRS latitude band, as formatCoordinate
///     writes it), "32n 333000 5077000" (zone and hemisphere, GeographicLib's form),
///     "n 2026525 1779521" (UPS); easting and northing in metres. Band letters C..M
///     are south, N..X north; the one clash is "S": uppercase is band S (32°N..40°N),
///     lowercase "s" the southern hemisphere.
///   MGRS: "32TLR3300077000" (the centre of the square it names)
/// Returns the position, or an error naming the text and why it is not a coordinate
/// (out of range latitude, bad MGRS square, ...). Never throws.
Result<LatLon> parseCoordinate(const std::string& text);

/// A position written every way the viewer's readout shows it.
struct CoordinateText {
    std::string decimal;  ///< "45.833333, 6.860000" (lat, lon; 6 decimals, lon in [-180, 180])
    std::string dms;      ///< "45°50'00.00\"N 6°51'36.00\"E" (0.01", about 0.3 m)
    /// "32T 333799 5077757": zone, MGRS latitude band, easting and northing rounded to
    /// 1 m; UPS near the poles as "n 2026525 1779521" (hemisphere, no band).
    std::string utm;
    std::string mgrs;  ///< "32TLR3379977756" (the 1 m square that holds the position)
};

/// Formats a WGS84 position. @attention latDeg in [-90, 90]; a position
/// GeographicLib cannot express (e.g. NaN) gives "-" in every field.
CoordinateText formatCoordinate(double latDeg, double lonDeg);

}  // namespace terracast
