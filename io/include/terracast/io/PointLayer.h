#pragma once
// Points from any OGR vector source (CSV with longitude/latitude columns, GeoJSON,
// GeoPackage, GPX waypoints, KML placemarks, Shapefile, ...): observers for
// `viewshed --observers`, places for `--labels`.

#include <optional>
#include <string>
#include <vector>

#include <terracast/core/Result.h>

namespace terracast::io {

/// One point, in WGS84.
struct NamedPoint {
    double lonDeg = 0, latDeg = 0;
    std::string name;             ///< the name field's value (empty without one)
    std::optional<double> value;  ///< the numeric field asked for (e.g. a height), if any
};

struct PointLayerOptions {
    /// The field with each point's name; empty: none. When given, it must exist.
    std::string nameField;
    /// A numeric field to read per point (e.g. an observer height); empty: none.
    /// When given it must exist; a point without a value has none.
    std::string valueField;
};

/// Every point geometry of every layer of `path` (multipoints give each point; a GPX
/// file's waypoints; lines and polygons are skipped), transformed to WGS84 from the
/// layer's CRS (none: taken as WGS84 lon/lat). A CSV is read with its lon/lat (or
/// longitude/latitude, x/y) columns. Fails, naming the file, when it cannot be
/// read, a field asked for is missing, or it holds no point.
Result<std::vector<NamedPoint>> readPointLayer(const std::string& path,
                                               const PointLayerOptions& options = {});

}  // namespace terracast::io
