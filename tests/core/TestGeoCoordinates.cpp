#include <cmath>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <ogr_spatialref.h>
#include <GeographicLib/Geodesic.hpp>
#include <catch2/catch.hpp>

#include <terracast/core/GeoCoordinates.h>

using namespace terracast;

namespace {

/// Geodesic distance on WGS84, metres.
double metersBetween(LatLon a, LatLon b) {
    double s12 = 0;
    GeographicLib::Geodesic::WGS84().Inverse(a.latDeg, a.lonDeg, b.latDeg, b.lonDeg, s12);
    return s12;
}

LatLon parsed(const std::string& text) {
    const Result<LatLon> r = parseCoordinate(text);
    INFO("text: " << text);
    if (!r) FAIL("parse failed: " << r.error());
    return r.value();
}

/// Longitudes a and b differ by at most `tol` degrees, modulo 360.
bool sameLongitude(double a, double b, double tol) {
    const double d = std::remainder(a - b, 360.0);
    return std::abs(d) <= tol;
}

/// Positions over the whole globe: random ones, the poles (UPS), the UTM/UPS limits,
/// the equator, the antimeridian and the Norway/Svalbard zone exceptions.
std::vector<LatLon> globePositions() {
    std::vector<LatLon> p = {{45.833333, 6.86},  {-8.01, -34.85},     {0.0, 0.0},
                             {-0.000001, 12.0},  {83.99, 20.0},       {84.01, -40.0},
                             {-79.99, 100.0},    {-80.01, -100.0},    {89.9999, 45.0},
                             {-89.9999, -135.0}, {60.5, 4.5},         {78.0, 10.0},
                             {12.0, 179.999999}, {-33.9, -179.999999}};
    std::mt19937 rng(20240611);
    std::uniform_real_distribution<double> lat(-90.0, 90.0), lon(-180.0, 180.0);
    for (int k = 0; k < 300; ++k) p.push_back({lat(rng), lon(rng)});
    return p;
}

}  // namespace

TEST_CASE("GeoCoordinates: GeographicLib's published examples parse in every notation",
          "[geocoordinates]") {
    // GeoCoords' documentation: "approximately the same (Ar Ramadi Bridge, Iraq)".
    const LatLon bridge = parsed("33.44 43.27");
    REQUIRE(bridge.latDeg == 33.44);
    REQUIRE(bridge.lonDeg == 43.27);
    for (const char* dms :
         {"N33d26.4' E43d16.2'", "43d16'12\"E 33d26'24\"N", "43:16:12E 33:26:24"}) {
        const LatLon p = parsed(dms);
        INFO(dms);
        REQUIRE(p.latDeg == Approx(33.44).margin(1e-12));
        REQUIRE(p.lonDeg == Approx(43.27).margin(1e-12));
    }
    for (const char* grid : {"38SLC3918701405", "38n 339188 3701405", "897039 3708229 37n"}) {
        INFO(grid);
        REQUIRE(metersBetween(parsed(grid), bridge) < 25.0);  // "approximately"
    }
    // Its MGRS squares and their centres in UTM, exactly.
    const std::pair<const char*, const char*> squares[] = {{"38SMB", "38n 450000 3650000"},
                                                           {"38SMB4484", "38n 444500 3684500"},
                                                           {"38SMB44148470", "38n 444145 3684705"}};
    for (const auto& [mgrs, utm] : squares) {
        INFO(mgrs << " = " << utm);
        REQUIRE(metersBetween(parsed(mgrs), parsed(utm)) < 1e-6);
    }
}

TEST_CASE("GeoCoordinates: the notations the fly-to box documents give one position",
          "[geocoordinates]") {
    const LatLon p = parsed("45.83 6.86");
    REQUIRE(p.latDeg == 45.83);
    REQUIRE(p.lonDeg == 6.86);
    for (const char* same :
         {"45.83, 6.86", "45.83,6.86", "  45.83 ,  6.86 ", "45°49'48\"N 6°51'36\"E",
          "45d49'48N 6d51'36E", "6d51'36E 45d49'48N"}) {
        const LatLon q = parsed(same);
        INFO(same);
        REQUIRE(q.latDeg == Approx(45.83).margin(1e-12));
        REQUIRE(q.lonDeg == Approx(6.86).margin(1e-12));
    }
    const LatLon south = parsed("-8.01 -34.85");
    REQUIRE(south.latDeg == -8.01);
    REQUIRE(south.lonDeg == -34.85);

    SECTION("a zone with its latitude band is the zone with its hemisphere") {
        const LatLon band = parsed("32T 333000 5077000"), hemisphere = parsed("32n 333000 5077000");
        REQUIRE(band.latDeg == hemisphere.latDeg);
        REQUIRE(band.lonDeg == hemisphere.lonDeg);
        REQUIRE(hemisphere.latDeg == Approx(45.83).margin(0.01));
        // The MGRS square 32TLR3300077000 is the 1 m square whose corner that is.
        REQUIRE(metersBetween(parsed("32TLR3300077000"), hemisphere) < 1.0);
        // Southern bands (C..M) are the southern hemisphere.
        REQUIRE(metersBetween(parsed("25L 296102 9114138"), parsed("25s 296102 9114138")) == 0.0);
        REQUIRE(metersBetween(parsed("25l 296102 9114138"), south) < 1.0);
        // Band S is northern; lowercase s stays GeographicLib's southern hemisphere.
        REQUIRE(parsed("38S 339188 3701405").latDeg == parsed("38n 339188 3701405").latDeg);
        REQUIRE(parsed("38s 339188 3701405").latDeg < 0.0);
        // Easting, northing, zone.
        REQUIRE(metersBetween(parsed("333000 5077000 32T"), hemisphere) == 0.0);
    }
}

TEST_CASE("GeoCoordinates: what is not a coordinate fails with a message naming the text",
          "[geocoordinates]") {
    const Result<LatLon> empty = parseCoordinate("");
    REQUIRE_FALSE(empty);
    REQUIRE_FALSE(empty.error().empty());
    REQUIRE_FALSE(parseCoordinate("  , ").ok());
    for (const char* bad :
         {"91 0", "-90.5 10", "abc", "32TLR331567789", "32TIR3315677890", "61T 333000 5077000",
          "32Z 333000 5077000", "nan nan", "inf 0", "1 2 3 4", "45.83 6.86 extra", "45.83 north"}) {
        const Result<LatLon> r = parseCoordinate(bad);
        INFO(bad);
        REQUIRE_FALSE(r);
        CHECK(r.error().find(bad) != std::string::npos);
        CHECK(r.error().find('\n') == std::string::npos);
    }
}

TEST_CASE("GeoCoordinates: every notation reads back to the position it was written from",
          "[geocoordinates]") {
    int ups = 0;
    for (const LatLon& p : globePositions()) {
        const CoordinateText t = formatCoordinate(p.latDeg, p.lonDeg);
        INFO("lat " << p.latDeg << " lon " << p.lonDeg << ": " << t.decimal << " | " << t.dms
                    << " | " << t.utm << " | " << t.mgrs);
        const LatLon decimal = parsed(t.decimal);
        REQUIRE(std::abs(decimal.latDeg - p.latDeg) <= 1e-6);
        REQUIRE(sameLongitude(decimal.lonDeg, p.lonDeg, 1e-6));
        const LatLon dms = parsed(t.dms), utm = parsed(t.utm), mgrs = parsed(t.mgrs);
        REQUIRE(metersBetween(dms, p) <= 1.0);
        REQUIRE(metersBetween(utm, p) <= 1.0);
        REQUIRE(metersBetween(mgrs, p) <= 1.0);
        // Text written from a parsed position is the text it was parsed from.
        CHECK(formatCoordinate(decimal.latDeg, decimal.lonDeg).decimal == t.decimal);
        CHECK(formatCoordinate(dms.latDeg, dms.lonDeg).dms == t.dms);
        // (On a zone's edge the read-back position may lie in the next zone.)
        const std::string utmAgain = formatCoordinate(utm.latDeg, utm.lonDeg).utm;
        if (utmAgain.substr(0, 3) == t.utm.substr(0, 3))
            CHECK(utmAgain == t.utm);
        else
            CHECK(std::abs(std::remainder(p.lonDeg, 6.0)) < 1e-5);
        CHECK(formatCoordinate(mgrs.latDeg, mgrs.lonDeg).mgrs == t.mgrs);
        if (p.latDeg >= 84.0 || p.latDeg < -80.0) ++ups;
    }
    REQUIRE(ups > 10);  // the polar caps were exercised
}

TEST_CASE("GeoCoordinates: formatted text has the documented form", "[geocoordinates]") {
    const CoordinateText alps = formatCoordinate(45.833333, 6.86);
    CHECK(alps.decimal == "45.833333, 6.860000");
    CHECK(alps.dms == "45\u00b050'00.00\"N 6\u00b051'36.00\"E");
    CHECK(alps.utm == "32T 333799 5077757");
    CHECK(alps.mgrs == "32TLR3379977756");
    const CoordinateText recife = formatCoordinate(-8.01, -34.85);
    CHECK(recife.decimal == "-8.010000, -34.850000");
    CHECK(recife.dms == "8\u00b000'36.00\"S 34\u00b051'00.00\"W");
    CHECK(recife.utm.rfind("25L ", 0) == 0);
    CHECK(recife.mgrs.rfind("25L", 0) == 0);
    const CoordinateText pole = formatCoordinate(88.0, 6.86);
    CHECK(pole.utm.rfind("n ", 0) == 0);  // UPS
    CHECK(pole.mgrs.rfind("Z", 0) == 0);
    for (const auto& [lat, lon] : {std::pair{NAN, 0.0}, {0.0, NAN}, {91.0, 0.0}, {-90.5, 0.0}}) {
        const CoordinateText none = formatCoordinate(lat, lon);
        CHECK(none.decimal == "-");
        CHECK(none.dms == "-");
        CHECK(none.utm == "-");
        CHECK(none.mgrs == "-");
    }
}

TEST_CASE("GeoCoordinates: UTM eastings and northings equal PROJ's", "[geocoordinates]") {
    // PROJ (through GDAL's OGR) is an implementation of transverse Mercator
    // independent of GeographicLib's.
    int compared = 0;
    for (const LatLon& p : globePositions()) {
        if (p.latDeg >= 84.0 || p.latDeg < -80.0) continue;  // UPS
        const CoordinateText t = formatCoordinate(p.latDeg, p.lonDeg);
        std::istringstream in(t.utm);
        std::string zone;
        double easting = 0, northing = 0;
        in >> zone >> easting >> northing;
        INFO(t.decimal << " -> " << t.utm);
        REQUIRE(in);
        const int number = std::stoi(zone);
        const bool north = zone.back() >= 'N';
        OGRSpatialReference wgs84, utm;
        REQUIRE(wgs84.importFromEPSG(4326) == OGRERR_NONE);
        REQUIRE(utm.importFromEPSG((north ? 32600 : 32700) + number) == OGRERR_NONE);
        wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        utm.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        const std::unique_ptr<OGRCoordinateTransformation> ct(
            OGRCreateCoordinateTransformation(&wgs84, &utm));
        REQUIRE(ct);
        double x = p.lonDeg, y = p.latDeg;
        REQUIRE(ct->Transform(1, &x, &y));
        // The text rounds to 1 m.
        CHECK(std::abs(easting - x) <= 0.5 + 1e-3);
        CHECK(std::abs(northing - y) <= 0.5 + 1e-3);
        ++compared;
    }
    REQUIRE(compared > 200);
}
