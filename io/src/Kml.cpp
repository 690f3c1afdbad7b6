#include <terracast/io/Kml.h>

#include <cmath>
#include <cstdio>

#include <terracast/core/Angles.h>
#include <terracast/io/TextFile.h>

namespace terracast::io {

namespace fs = std::filesystem;

namespace {

std::string xmlEscape(const std::string& text) {
    std::string out;
    for (char c : text) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            case '\'':
                out += "&apos;";
                break;
            default:
                out += c;
        }
    }
    return out;
}

/// Round-trip precision: KML readers get the camera's doubles exactly.
std::string number(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

}  // namespace

std::string photoOverlayKml(const PhotoOverlay& o) {
    const double halfY = 0.5 * o.fovYDeg;
    const double aspect = double(o.width) / double(o.height);
    const double halfX = degrees(std::atan(std::tan(radians(halfY)) * aspect));
    std::string k;
    k += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    k += "<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n";
    k += "  <PhotoOverlay>\n";
    k += "    <name>" + xmlEscape(o.name) + "</name>\n";
    k += "    <Camera>\n";
    k += "      <longitude>" + number(o.pose.lonDeg) + "</longitude>\n";
    k += "      <latitude>" + number(o.pose.latDeg) + "</latitude>\n";
    k += "      <altitude>" + number(o.pose.heightMeters) + "</altitude>\n";
    k += "      <heading>" + number(o.pose.headingDeg) + "</heading>\n";
    k += "      <tilt>" + number(o.pose.pitchDeg + 90.0) + "</tilt>\n";
    k += "      <roll>" + number(o.pose.rollDeg) + "</roll>\n";
    k += "      <altitudeMode>absolute</altitudeMode>\n";
    k += "    </Camera>\n";
    k += "    <Icon>\n";
    k += "      <href>" + xmlEscape(o.imageHref) + "</href>\n";
    k += "    </Icon>\n";
    k += "    <ViewVolume>\n";
    k += "      <leftFov>" + number(-halfX) + "</leftFov>\n";
    k += "      <rightFov>" + number(halfX) + "</rightFov>\n";
    k += "      <bottomFov>" + number(-halfY) + "</bottomFov>\n";
    k += "      <topFov>" + number(halfY) + "</topFov>\n";
    k += "      <near>" + number(o.nearMeters) + "</near>\n";
    k += "    </ViewVolume>\n";
    k += "    <shape>rectangle</shape>\n";
    k += "  </PhotoOverlay>\n";
    k += "</kml>\n";
    return k;
}

Status writePhotoOverlayKml(const fs::path& path, const PhotoOverlay& overlay) {
    return writeTextFile(path, photoOverlayKml(overlay), "the KML file");
}

Status stagePhotoOverlayKml(OutputSet& outputs, const fs::path& path, const PhotoOverlay& overlay) {
    return stageTextFile(outputs, path, photoOverlayKml(overlay), "the KML file");
}

}  // namespace terracast::io
