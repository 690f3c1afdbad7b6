#include <terracast/io/PointLayer.h>

#include <memory>

#include <cpl_string.h>
#include <gdal_priv.h>
#include <ogrsf_frmts.h>

#include <terracast/io/GdalError.h>
#include <terracast/io/InputFile.h>

namespace terracast::io {

namespace {

bool isGpx(const GDALDataset& ds) {
    const GDALDriver* driver = const_cast<GDALDataset&>(ds).GetDriver();
    return driver && EQUAL(driver->GetDescription(), "GPX");
}

}  // namespace

Result<std::vector<NamedPoint>> readPointLayer(const std::string& path,
                                               const PointLayerOptions& options) {
    using R = Result<std::vector<NamedPoint>>;
    ensureGdalRegistered();
    GdalErrorCapture errors;
    if (auto ok = checkRegularInput(path, "a point file"); !ok) return R::failure(ok.error());
    CPLStringList open;
    // CSV: the usual names of the coordinate columns.
    open.SetNameValue("X_POSSIBLE_NAMES", "lon,long,longitude,x,lng,LON,LONG,LONGITUDE,X");
    open.SetNameValue("Y_POSSIBLE_NAMES", "lat,latitude,y,LAT,LATITUDE,Y");
    open.SetNameValue("KEEP_GEOM_COLUMNS", "NO");
    std::unique_ptr<GDALDataset> ds(GDALDataset::Open(
        path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, open.List(), nullptr));
    if (!ds) return R::failure(path + ": not a vector file GDAL/OGR can read" + errors.detail());
    OGRSpatialReference wgs84;
    wgs84.SetWellKnownGeogCS("WGS84");
    wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    std::vector<NamedPoint> points;
    bool sawNameField = options.nameField.empty(), sawValueField = options.valueField.empty();
    const bool gpx = isGpx(*ds);
    for (OGRLayer* layer : ds->GetLayers()) {
        // A GPX file's points are its waypoints; its track and route points are
        // vertices of lines.
        if (gpx && !EQUAL(layer->GetName(), "waypoints")) continue;
        OGRFeatureDefn* defn = layer->GetLayerDefn();
        const int nameIndex =
            options.nameField.empty() ? -1 : defn->GetFieldIndex(options.nameField.c_str());
        const int valueIndex =
            options.valueField.empty() ? -1 : defn->GetFieldIndex(options.valueField.c_str());
        sawNameField = sawNameField || nameIndex >= 0;
        sawValueField = sawValueField || valueIndex >= 0;
        std::unique_ptr<OGRCoordinateTransformation> toWgs84;
        if (const OGRSpatialReference* srs = layer->GetSpatialRef()) {
            OGRSpatialReference source(*srs);
            source.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
            if (!source.IsSame(&wgs84)) {
                toWgs84.reset(OGRCreateCoordinateTransformation(&source, &wgs84));
                if (!toWgs84)
                    return R::failure(path + ": layer " + layer->GetName() +
                                      ": no transformation from its CRS to WGS84" +
                                      errors.detail());
            }
        }
        layer->ResetReading();
        for (auto& feature : *layer) {
            const OGRGeometry* geometry = feature->GetGeometryRef();
            if (!geometry) continue;
            std::vector<OGRPoint> found;
            const OGRwkbGeometryType flat = wkbFlatten(geometry->getGeometryType());
            if (flat == wkbPoint) {
                found.push_back(*geometry->toPoint());
            } else if (flat == wkbMultiPoint) {
                for (const OGRPoint* p : *geometry->toMultiPoint()) found.push_back(*p);
            } else {
                continue;
            }
            for (OGRPoint& p : found) {
                double x = p.getX(), y = p.getY();
                if (toWgs84 && !toWgs84->Transform(1, &x, &y))
                    return R::failure(path + ": a point cannot be transformed to WGS84" +
                                      errors.detail());
                NamedPoint q;
                q.lonDeg = x;
                q.latDeg = y;
                if (nameIndex >= 0) q.name = feature->GetFieldAsString(nameIndex);
                if (valueIndex >= 0 && feature->IsFieldSetAndNotNull(valueIndex))
                    q.value = feature->GetFieldAsDouble(valueIndex);
                points.push_back(q);
            }
        }
    }
    if (!sawNameField)
        return R::failure(path + ": no field '" + options.nameField + "' for the points' names");
    if (!sawValueField)
        return R::failure(path + ": no field '" + options.valueField + "'");
    if (points.empty()) return R::failure(path + ": holds no point");
    return R(std::move(points));
}

}  // namespace terracast::io
