#include <terracast/core/GeoCoordinates.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <vector>

#include <GeographicLib/DMS.hpp>
#include <GeographicLib/GeoCoords.hpp>

namespace terracast {

namespace {

/// The text split at spaces and commas, as GeoCoords splits it.
std::vector<std::string> tokens(const std::string& text) {
    std::vector<std::string> out;
    std::string cur;
    for (const char c : text) {
        if (c == ',' || std::isspace(static_cast<unsigned char>(c))) {
            if (!cur.empty()) out.push_back(std::move(cur));
            cur.clear();
        } else {
            cur += c;
        }
    }
    if (!cur.empty()) out.push_back(std::move(cur));
    return out;
}

/// GeoCoords reads a UTM zone as a number and a hemisphere ("32n", "32s"); GIS users
/// (and formatCoordinate) write the MGRS latitude band instead ("32T"). Rewrites a
/// zone with a band letter to its hemisphere; leaves anything else to GeoCoords.
///
/// Bands C..M are south, N..X north. The one clash is "s": lowercase is
/// GeographicLib's south, uppercase "S" is band S (32°N..40°N), as formatCoordinate
/// writes it.
std::string hemisphereFromBand(const std::string& zone) {
    if (zone.size() < 2 || zone.size() > 3) return zone;
    for (std::size_t k = 0; k + 1 < zone.size(); ++k)
        if (!std::isdigit(static_cast<unsigned char>(zone[k]))) return zone;
    const char letter = zone.back();
    if (letter == 's' || letter == 'n') return zone;
    const char band = char(std::toupper(static_cast<unsigned char>(letter)));
    const std::string south = "CDEFGHJKLM", north = "NPQRSTUVWX";
    const std::string number = zone.substr(0, zone.size() - 1);
    if (south.find(band) != std::string::npos) return number + "s";
    if (north.find(band) != std::string::npos) return number + "n";
    return zone;
}

/// The text GeoCoords should read: three-part UTM positions with a band letter
/// rewritten (the zone first, or last as in "339188 3701405 38S").
std::string geoCoordsText(const std::string& text) {
    std::vector<std::string> parts = tokens(text);
    if (parts.size() != 3) return text;
    parts.front() = hemisphereFromBand(parts.front());
    parts.back() = hemisphereFromBand(parts.back());
    return parts[0] + " " + parts[1] + " " + parts[2];
}

/// GeographicLib's messages on one line.
std::string oneLine(std::string s) {
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    return s;
}

/// One angle as DMS with 0.01" (about 0.3 m), hemisphere letter, degree sign, no
/// zero padding of the degrees: 6°51'36.00"E.
std::string dmsText(double angleDeg, GeographicLib::DMS::flag hemisphere) {
    std::string s = GeographicLib::DMS::Encode(angleDeg, GeographicLib::DMS::SECOND, 2, hemisphere);
    const std::size_t d = s.find('d');
    if (d == std::string::npos) return s;
    std::size_t lead = 0;
    while (lead + 1 < d && s[lead] == '0') ++lead;
    return s.substr(lead, d - lead) + "\u00b0" + s.substr(d + 1);
}

}  // namespace

Result<LatLon> parseCoordinate(const std::string& text) {
    if (tokens(text).empty())
        return Result<LatLon>::failure(
            "empty coordinate: type \"lat lon\" (degrees or DMS), UTM \"32T 333000 5077000\" "
            "or MGRS \"32TLR3300077000\"");
    try {
        const GeographicLib::GeoCoords c(geoCoordsText(text));
        const LatLon p{c.Latitude(), c.Longitude()};
        if (!std::isfinite(p.latDeg) || !std::isfinite(p.lonDeg))
            return Result<LatLon>::failure("\"" + text + "\" is not a coordinate: not a number");
        return p;
    } catch (const GeographicLib::GeographicErr& e) {
        return Result<LatLon>::failure("\"" + text +
                                       "\" is not a coordinate: " + oneLine(e.what()));
    } catch (const std::exception& e) {
        return Result<LatLon>::failure("\"" + text +
                                       "\" is not a coordinate: " + oneLine(e.what()));
    }
}

CoordinateText formatCoordinate(double latDeg, double lonDeg) {
    CoordinateText t{"-", "-", "-", "-"};
    if (!std::isfinite(latDeg) || !std::isfinite(lonDeg) || std::abs(latDeg) > 90.0) return t;
    try {
        const GeographicLib::GeoCoords c(latDeg, lonDeg);
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.6f, %.6f", c.Latitude(), c.Longitude());
        CoordinateText out;
        out.decimal = buf;
        out.dms = dmsText(c.Latitude(), GeographicLib::DMS::LATITUDE) + " " +
                  dmsText(c.Longitude(), GeographicLib::DMS::LONGITUDE);
        out.mgrs = c.MGRSRepresentation(0);
        // "32n 333799 5077757" with the hemisphere replaced by the MGRS latitude band
        // ("32T"); UPS ("n 2026525 1779521") has no band and keeps GeographicLib's form.
        out.utm = c.UTMUPSRepresentation(0);
        if (c.Zone() != GeographicLib::UTMUPS::UPS) {
            const std::string gridZone = c.MGRSRepresentation(-6);  // "32T"
            const std::size_t h = out.utm.find_first_of("ns");
            if (h != std::string::npos && !gridZone.empty()) out.utm[h] = gridZone.back();
        }
        return out;
    } catch (const std::exception&) {
        return t;
    }
}

}  // namespace terracast
