#include "ViewLabels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <terracast/core/HeightField.h>
#include <terracast/core/Peaks.h>
#include <terracast/io/PointLayer.h>

#include "Options.h"

namespace terracast::app {

void LabelOptions::add(CLI::App& cmd) {
    cmd.add_option("--labels", labels,
                   "label the points of a point file (any OGR point layer) that the camera sees");
    cmd.add_option("--label-field", labelField, "--labels: the field holding each point's name")
        ->capture_default_str();
    cmd.add_option("--peaks", peaksProminence,
                   "label the summits of the DEM with at least this topographic prominence "
                   "(metres) that the camera sees");
    cmd.add_option("--label-size", labelSizePx, "label text height in pixels")
        ->capture_default_str();
}

namespace {
std::string metres(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f m", v);
    return buf;
}
}  // namespace

ViewLabels::ViewLabels(const LabelOptions& options, const Terrain& terrain, const World& world)
    : _options(options) {
    if (options.peaksProminence != 0 &&
        !(options.peaksProminence > 0 && options.peaksProminence < 1e5))
        throw UserError{"--peaks must be a prominence in metres, more than 0"};
    if (options.labelSizePx < 6 || options.labelSizePx > 200)
        throw UserError{"--label-size must be 6 to 200 pixels"};
    auto addPlace = [&](glm::dvec2 grid, std::string text) {
        const auto ground = surfaceHeight(terrain.heights, grid.x, grid.y);
        if (!ground) return;
        Place p;
        p.grid = grid;
        p.elevation = *ground;
        const glm::dvec3 llh =
            world.lonLatHeightFromWorld(world.worldFromGrid(glm::dvec3(grid, *ground)));
        p.lonDeg = llh.x;
        p.latDeg = llh.y;
        p.text = std::move(text);
        _places.push_back(std::move(p));
    };
    if (!options.labels.empty()) {
        io::PointLayerOptions read;
        read.nameField = options.labelField;
        auto points = io::readPointLayer(options.labels, read);
        if (!points) throw UserError{points.error()};
        for (const io::NamedPoint& p : points.value()) {
            const glm::dvec3 g = world.gridFromWorld(
                world.worldFromLonLatHeight(glm::dvec3(p.lonDeg, p.latDeg, 0.0)));
            addPlace(glm::dvec2(g), p.name);  // points off the DEM or over holes: skipped
        }
    }
    if (options.peaksProminence > 0) {
        for (const Peak& k : findPeaks(terrain.heights, options.peaksProminence))
            addPlace(glm::dvec2(k.i, k.j), metres(k.height));
    }
    if (_places.empty()) return;
    _holes.emplace(terrain.heights);
    auto font = io::defaultLabelFont(options.labelSizePx);
    if (!font) throw UserError{font.error()};
    _font = font.value();
}

ViewLabels::Drawn ViewLabels::draw(RgbImage& image, const Terrain& terrain, const World& world,
                                   const Camera& camera, double scale) const {
    Drawn drawn;
    if (_places.empty()) return drawn;
    std::vector<glm::dvec3> points;
    for (const Place& p : _places)
        points.push_back(world.worldFromGrid(glm::dvec3(p.grid, p.elevation)));
    drawn.seen = pointsInView(terrain, *_holes, world, camera, points);
    io::LabelFont font = *_font;
    font.sizePx = std::max(6, int(std::lround(_options.labelSizePx * scale)));
    // Nearest first for file points would crowd the foreground; keep the file's (or
    // the prominence's) order, which is the caller's priority.
    std::vector<LabelRequest> requests;
    std::vector<std::string> texts(_places.size());
    for (const SeenPoint& s : drawn.seen) {
        texts[s.index] = _places[s.index].text;
        const glm::ivec2 size = io::labelTextSize(font, texts[s.index]);
        requests.push_back({s.index, s.pixel, size.x, size.y});
    }
    drawn.boxes = placeLabels(requests, image.width, image.height);
    if (auto ok = io::drawLabels(image, drawn.boxes, texts, font); !ok) throw UserError{ok.error()};
    return drawn;
}

}  // namespace terracast::app
