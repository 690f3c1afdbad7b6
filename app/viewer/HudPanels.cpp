// The viewer's HUD (Dear ImGui): the main panel with statistics, camera and
// settings, the cursor readout, the measurement panel and profile, the markers of
// measured points, and the help.
#include "ViewerWindow.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <imgui.h>

#include <terracast/core/GeoCoordinates.h>

namespace terracast::app::viewer {

namespace {

// Secondary text in the panels: light grey, readable on their dark background.
const ImVec4 kLegText(0.82f, 0.84f, 0.88f, 1.0f);

/// The dataset's first file and how many more form the mosaic.
std::string datasetTitle(const std::vector<std::string>& sources) {
    if (sources.empty()) return "";
    std::string title = std::filesystem::path(sources.front()).filename().string();
    if (sources.size() > 1)
        title += " + " + std::to_string(sources.size() - 1) + " more (" +
                 std::to_string(sources.size()) + " files)";
    return title;
}

const char* compassPoint(double azimuthDeg) {
    static const char* names[] = {"N", "NE", "E", "SE", "S", "SW", "W", "NW"};
    if (!std::isfinite(azimuthDeg)) return "flat";
    return names[int(std::floor(std::fmod(azimuthDeg + 22.5, 360.0) / 45.0)) % 8];
}

std::string formatDistance(double meters) {
    char buf[64];
    if (std::abs(meters) >= 10000)
        std::snprintf(buf, sizeof buf, "%.2f km", meters / 1000.0);
    else
        std::snprintf(buf, sizeof buf, "%.1f m", meters);
    return buf;
}

}  // namespace

std::string cameraArgument(const GeodeticPose& p, double fovDeg) {
    char fov[32];
    std::snprintf(fov, sizeof fov, "%.3f", fovDeg);
    return "--camera " + poseString(p) + " --fov " + fov;
}

std::vector<std::optional<glm::dvec2>> ViewerWindow::markerImagePoints(const Camera& cam) const {
    std::vector<std::optional<glm::dvec2>> at;
    for (const MeasuredPoint& p : _measurement.points()) {
        const glm::dvec3 w = _world.worldFromGrid({p.grid.x, p.grid.y, p.elevation});
        const auto image = imagePointFromWorld(cam, w);
        std::optional<glm::dvec2> shown;
        if (image && image->x >= 0 && image->y >= 0 && image->x < cam.width &&
            image->y < cam.height) {
            // Visible when the ray towards it hits nothing much nearer.
            const auto seen = pickImagePoint(_terrain, _world, cam, image->x, image->y);
            const double distance = glm::length(w - cam.position);
            const double seenDistance =
                seen ? glm::length(exaggerated(*seen) - cam.position) : INFINITY;
            if (seenDistance >= distance * (1.0 - 1e-3) - 0.5) shown = glm::dvec2(*image);
        }
        at.push_back(shown);
    }
    return at;
}

void ViewerWindow::drawMarkers() {
    if (_measurement.points().empty()) return;
    const double sx = _fbWidth > 0 ? double(_winWidth) / _fbWidth : 1.0;
    ImDrawList* draw = ImGui::GetBackgroundDrawList();
    std::vector<std::optional<ImVec2>> screen;
    for (const auto& p : markerImagePoints(camera()))
        screen.push_back(p ? std::optional<ImVec2>(ImVec2(float(p->x * sx), float(p->y * sx)))
                           : std::nullopt);
    const ImU32 line = IM_COL32(255, 220, 40, 230);
    for (std::size_t k = 1; k < screen.size(); ++k)
        if (screen[k - 1] && screen[k]) draw->AddLine(*screen[k - 1], *screen[k], line, 2.0f);
    for (std::size_t k = 0; k < screen.size(); ++k) {
        if (!screen[k]) continue;
        draw->AddCircleFilled(*screen[k], 5.0f, IM_COL32(230, 40, 40, 255));
        draw->AddCircle(*screen[k], 5.0f, IM_COL32(255, 255, 255, 255), 0, 1.5f);
        const std::string label = std::to_string(k + 1);
        draw->AddText(ImVec2(screen[k]->x + 7, screen[k]->y - 16), IM_COL32(255, 255, 255, 255),
                      label.c_str());
    }
}

void ViewerWindow::drawMainPanel() {
    ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowBgAlpha(0.78f);
    ImGui::Begin("terracast", nullptr,
                 ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings);
    const io::DatasetInfo& info = _dataset.info();
    ImGui::Text("%s  %dx%d  %s", datasetTitle(info.sources).c_str(), info.width, info.height,
                info.hasCrs ? info.crsName.c_str() : "no CRS");
    const double fps =
        _frameTimes.size() > 1
            ? double(_frameTimes.size() - 1) /
                  std::chrono::duration<double>(_frameTimes.back() - _frameTimes.front()).count()
            : 0.0;
    if (_shown) {
        const FrameStats& s = _shown->stats;
        ImGui::Text("%.1f frames/s  %dx%d%s  %s", fps, _shown->job.width, _shown->job.height,
                    refined() ? "" : " (moving)", toString(_worker.activeMode()));
        ImGui::Text("GPU pass %.1f ms  wait %.1f  CPU cast %.1f  shade %.1f ms", s.gpuMs, s.waitMs,
                    s.castMs, _shown->shadeMs);
        ImGui::Text("cells/ray %.2f  sky %.0f %%  boxes %zu", s.cellsPerRay(),
                    100.0 * s.skyFraction(), s.boxes);
        if (_setup.labels.any())
            ImGui::Text("labels %s: %zu seen, %zu labelled (L)",
                        _shown->job.shade.labels ? "on" : "off", _shown->labelsSeen,
                        _shown->labelsDrawn);
    } else {
        ImGui::Text("casting the first frame...");
    }
    const GeodeticPose& p = _controls.pose();
    ImGui::Separator();
    ImGui::Text("lat %.6f  lon %.6f  height %.1f m (%.1f above ground)", p.latDeg, p.lonDeg,
                p.heightMeters, _controls.heightAboveTerrainMeters());
    ImGui::Text("heading %.1f  pitch %.1f  fov %.1f", p.headingDeg, p.pitchDeg,
                _controls.fovYDeg());
    if (ImGui::Button("Copy --camera (C)"))
        ImGui::SetClipboardText(cameraArgument(p, _controls.fovYDeg()).c_str());
    ImGui::SameLine();
    if (ImGui::Button("Save")) saveCamera(_cameraPath);
    ImGui::SameLine();
    if (ImGui::Button("Load")) loadCamera(_cameraPath);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(160);
    ImGui::InputText("##camfile", _cameraPath, sizeof _cameraPath);
    ImGui::SetNextItemWidth(260);
    if (ImGui::InputTextWithHint("Fly to", "lat lon | DMS | UTM | MGRS", _flyToText,
                                 sizeof _flyToText, ImGuiInputTextFlags_EnterReturnsTrue))
        flyTo(_flyToText);
    if (!_flyToError.empty())
        ImGui::TextColored(ImVec4(1, 0.5f, 0.4f, 1), "%s", _flyToError.c_str());
    if (ImGui::CollapsingHeader("Settings")) drawSettings();
    if (!_status.empty() && secondsSince(_statusTime) < 6.0)
        ImGui::TextColored(ImVec4(0.6f, 0.9f, 1, 1), "%s", _status.c_str());
    ImGui::TextDisabled("F1: controls");
    ImGui::End();
}

void ViewerWindow::drawSettings() {
    float exaggeration = float(_cast.exaggeration);
    ImGui::SliderFloat("exaggeration", &exaggeration, 0.5f, 10.0f, "%.2f");
    if (ImGui::IsItemDeactivatedAfterEdit()) setExaggeration(exaggeration);
    float az = float(_shade.sunAzimuthDeg), alt = float(_shade.sunAltitudeDeg);
    if (ImGui::SliderFloat("sun azimuth", &az, 0.0f, 360.0f, "%.0f")) _shade.sunAzimuthDeg = az;
    if (ImGui::SliderFloat("sun altitude", &alt, 0.0f, 90.0f, "%.0f")) _shade.sunAltitudeDeg = alt;
    ImGui::Checkbox("shadows", &_shade.shadows);
    if (!_imagery.layers().empty()) ImGui::Checkbox("imagery", &_shade.imagery);
    if (!_setup.shading.colorRamp.empty()) ImGui::Checkbox("colour ramp file", &_shade.colorRamp);
    if (_setup.labels.any()) ImGui::Checkbox("labels (L)", &_shade.labels);
    float fov = float(_controls.fovYDeg());
    if (ImGui::SliderFloat("fov", &fov, 10.0f, 100.0f, "%.0f")) _controls.setFov(fov);
    static const TraversalMode modes[] = {TraversalMode::Grid, TraversalMode::Pyramid,
                                          TraversalMode::Raster, TraversalMode::RasterPyramid};
    if (ImGui::BeginCombo("traversal", toString(_cast.mode))) {
        for (TraversalMode m : modes)
            if (ImGui::Selectable(toString(m), m == _cast.mode)) _cast.mode = m;
        ImGui::EndCombo();
    }
    if (usesStartDistances(_cast.mode)) {
        bool automatic = _cast.boxes.automatic;
        if (ImGui::Checkbox("auto box cut", &automatic)) _cast.boxes.automatic = automatic;
        if (!automatic) {
            ImGui::SliderInt("box level", &_boxLevel, 0, std::max(0, _terrain.pyramid.topLevel()));
            if (ImGui::IsItemDeactivatedAfterEdit()) _cast.boxes.level = _boxLevel;
        }
    }
    const std::string gpu = _worker.gpuSummary();
    if (!gpu.empty()) ImGui::TextDisabled("%s", gpu.c_str());
}

void ViewerWindow::drawReadout() {
    if (_hoverDirty) {
        _hover = _cursorX >= 0 && _cursorX < _winWidth && _cursorY >= 0 && _cursorY < _winHeight
                     ? pickAt(_cursorX, _cursorY)
                     : std::nullopt;
        if (_hover) _hoverReadout = surfaceReadout(_terrain, _world, *_hover);
        _hoverDirty = false;
    }
    if (!_hover) return;
    const SurfacePoint& s = *_hover;
    ImGui::SetNextWindowPos(ImVec2(8, float(_winHeight) - 8), ImGuiCond_Always, ImVec2(0, 1));
    ImGui::SetNextWindowBgAlpha(0.7f);
    ImGui::Begin("cursor", nullptr,
                 ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings |
                     ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoFocusOnAppearing |
                     ImGuiWindowFlags_NoInputs);
    const std::string& unit = _dataset.info().heightUnit;
    if (_dataset.geo().isGeographic()) {
        const CoordinateText t = formatCoordinate(s.latDeg, s.lonDeg);
        ImGui::Text("%s   %s", t.decimal.c_str(), t.dms.c_str());
        ImGui::Text("UTM %s   MGRS %s", t.utm.c_str(), t.mgrs.c_str());
    }
    ImGui::Text("CRS x %.3f  y %.3f", s.crs.x, s.crs.y);
    const SurfaceReadout& r = _hoverReadout;
    ImGui::Text("elevation %.2f %s (surface)   nearest sample (%d, %d) %.2f %s", s.elevation,
                unit.c_str(), r.sampleI, r.sampleJ, r.sampleHeight, unit.c_str());
    ImGui::Text("slope %.1f deg   aspect %.0f deg (%s)   distance %s", r.slopeDeg, r.aspectDeg,
                compassPoint(r.aspectDeg), formatDistance(s.distanceMeters).c_str());
    ImGui::End();
}

ImVec2 ViewerWindow::measurePanelCorner() const {
    const double sx = _fbWidth > 0 ? double(_winWidth) / _fbWidth : 1.0;
    const ImVec2 bottom(float(_winWidth) - 8, float(_winHeight) - 8), top(float(_winWidth) - 8, 8);
    const auto points = markerImagePoints(camera());
    auto covered = [&](bool atTop) {
        const float x0 = float(_winWidth) - 8 - _measurePanelSize.x;
        const float y0 = atTop ? 8.0f : float(_winHeight) - 8 - _measurePanelSize.y;
        int n = 0;
        for (const auto& p : points)
            if (p && float(p->x * sx) >= x0 - 8 && float(p->y * sx) >= y0 - 8 &&
                float(p->y * sx) <= y0 + _measurePanelSize.y + 8)
                ++n;
        return n;
    };
    return covered(true) < covered(false) ? top : bottom;
}

void ViewerWindow::drawMeasurePanel() {
    const auto& points = _measurement.points();
    if (points.empty()) return;
    // In the right-hand corner (bottom, else top) that covers fewer of the points,
    // judged by the panel's size in the last frame.
    const ImVec2 corner = measurePanelCorner();
    ImGui::SetNextWindowPos(corner, ImGuiCond_Always,
                            ImVec2(1, corner.y < 0.5f * float(_winHeight) ? 0.0f : 1.0f));
    ImGui::SetNextWindowBgAlpha(0.8f);
    ImGui::Begin("measure", nullptr,
                 ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings);
    _measurePanelSize = ImGui::GetWindowSize();
    const std::string& unit = _dataset.info().heightUnit;
    for (std::size_t k = 0; k < points.size(); ++k) {
        const MeasuredPoint& p = points[k];
        ImGui::Text("%zu  %.6f, %.6f  %.1f %s", k + 1, p.latDeg, p.lonDeg, p.elevation,
                    unit.c_str());
        if (k > 0) {
            const MeasuredSegment& s = _measurement.segments()[k - 1];
            ImGui::TextColored(kLegText, "   %s at %.1f deg, slant %s, dh %+.1f %s",
                               formatDistance(s.geodesicMeters).c_str(), s.azimuthDeg,
                               formatDistance(s.slantMeters).c_str(), s.heightDifference,
                               unit.c_str());
        }
    }
    if (points.size() > 1) {
        ImGui::Text("total %s (geodesic, WGS84)",
                    formatDistance(_measurement.totalGeodesicMeters()).c_str());
        if (_lineOfSight) {
            // From the second-last point (eye --observer-height up) to the last, over the
            // exact surface.
            if (_lineOfSight->visible)
                ImGui::Text("line of sight %zu -> %zu: clear, %.1f m above the ground at worst",
                            points.size() - 1, points.size(), _lineOfSight->clearanceMeters);
            else
                ImGui::Text("line of sight %zu -> %zu: blocked %s from %zu", points.size() - 1,
                            points.size(), formatDistance(_lineOfSight->obstructionMeters).c_str(),
                            points.size() - 1);
        }
        if (!_profilePlot.empty()) {
            float lo = INFINITY, hi = -INFINITY;
            for (float h : _profilePlot)
                if (!std::isnan(h)) lo = std::min(lo, h), hi = std::max(hi, h);
            char overlay[96];
            std::snprintf(overlay, sizeof overlay, "%.0f..%.0f %s over %s", lo, hi, unit.c_str(),
                          formatDistance(_profile.back().distanceMeters).c_str());
            // Axes: heights at the plot's top and bottom, distance along the path below.
            ImGui::TextColored(kLegText, "height (%s), top %.0f", unit.c_str(), hi);
            ImGui::PlotLines("##profile", _profilePlot.data(), int(_profilePlot.size()), 0, overlay,
                             lo, hi + 1e-3f, ImVec2(300, 90));
            ImGui::TextColored(kLegText, "bottom %.0f; distance 0 .. %s along the path", lo,
                               formatDistance(_profile.back().distanceMeters).c_str());
        }
    }
    if (ImGui::Button("Undo")) {
        _measurement.undo();
        measurementChanged();
    }
    ImGui::SameLine();
    if (ImGui::Button("Clear")) {
        _measurement.clear();
        measurementChanged();
    }
    ImGui::SameLine();
    if (ImGui::Button("Copy")) ImGui::SetClipboardText(_measurement.text().c_str());
    ImGui::SameLine();
    if (ImGui::Button("CSV")) saveProfile(_profilePath);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(110);
    ImGui::InputText("##csv", _profilePath, sizeof _profilePath);
    ImGui::End();
}

void ViewerWindow::saveProfile(const std::string& path) {
    try {
        writeText(path, profileCsv(_profile), "the profile");
        status("wrote " + path);
    } catch (const UserError& e) {
        if (_scripted) throw;
        status(e.message);
    }
}

void ViewerWindow::drawHelp() {
    ImGui::SetNextWindowPos(ImVec2(0.5f * float(_winWidth), 0.5f * float(_winHeight)),
                            ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowBgAlpha(0.9f);
    ImGui::Begin("controls (F1 or ? to close)", &_showHelp,
                 ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings);
    static const char* lines[][2] = {
        {"left drag", "orbit about the terrain point under the cursor"},
        {"right / middle drag", "pan (the grabbed point follows the cursor)"},
        {"wheel, PageUp/PageDown", "zoom towards the cursor / the view centre"},
        {"shift + left drag, arrows", "heading and tilt in place"},
        {"W A S D, Q E", "fly (speed follows the height above ground)"},
        {"F", "fly mode: left drag looks around"},
        {"left click", "place a measurement point"},
        {"Backspace / Ctrl+Z", "remove the last point"},
        {"Delete / Escape", "clear the points"},
        {"Ctrl+C", "copy the measurements"},
        {"O", "observer at the last point: tint what it sees (O again: off)"},
        {"L", "labels of --labels / --peaks on / off"},
        {"C", "copy the camera as a --camera argument"},
        {"Ctrl+S / Ctrl+L", "save / load the camera file named in the panel"},
        {"F12 or P", "snapshot: PNG + .georef.tif + .camera.json"},
        {"Home", "reset the view"},
        {"H", "hide / show the panels"},
        {"F1 or ?", "this help"},
    };
    if (ImGui::BeginTable("keys", 2)) {
        for (const auto& l : lines) {
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(l[0]);
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(l[1]);
        }
        ImGui::EndTable();
    }
    ImGui::End();
}
}  // namespace terracast::app::viewer
