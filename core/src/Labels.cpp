#include <terracast/core/Labels.h>

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include <terracast/core/Picking.h>

namespace terracast {

std::vector<SeenPoint> pointsInView(const Terrain& terrain, const HoleTiles& holes,
                                    const World& world, const Camera& camera,
                                    const std::vector<glm::dvec3>& points, double liftMeters) {
    std::vector<std::optional<SeenPoint>> seen(points.size());
    const SightOrigin origin = SightOrigin::at(terrain, world, camera.position);
    tbb::parallel_for(std::size_t(0), points.size(), [&](std::size_t k) {
        const auto pixel = imagePointFromWorld(camera, points[k]);
        if (!pixel || pixel->x < 0 || pixel->y < 0 || pixel->x >= camera.width ||
            pixel->y >= camera.height)
            return;
        const glm::dvec3 raised =
            points[k] + (liftMeters * terrain.frame.exaggeration) * world.upAt(points[k]);
        TraversalStats stats;
        if (!SightLine(terrain, holes, world, origin, raised).clear(stats)) return;
        seen[k] = SeenPoint{k, *pixel, glm::length(points[k] - camera.position)};
    });
    std::vector<SeenPoint> out;
    for (const auto& s : seen)
        if (s) out.push_back(*s);
    return out;
}

namespace {
struct Rect {
    int x0, y0, x1, y1;
    bool overlaps(const Rect& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
    bool contains(glm::dvec2 p) const { return p.x >= x0 && p.x < x1 && p.y >= y0 && p.y < y1; }
};
}  // namespace

std::vector<LabelBox> placeLabels(const std::vector<LabelRequest>& requests, int width,
                                  int height, int padding) {
    std::vector<Rect> taken;  // boxes and leaders placed
    std::vector<LabelBox> out;
    static constexpr int kLeaders[] = {10, 18, 28, 40, 56, 76, 100};
    for (const LabelRequest& r : requests) {
        if (!(r.anchor.x >= 0 && r.anchor.y >= 0 && r.anchor.x < width && r.anchor.y < height))
            continue;
        const int w = r.textWidth + 2 * padding, h = r.textHeight + 2 * padding;
        const int ax = int(std::floor(r.anchor.x)), ay = int(std::floor(r.anchor.y));
        for (const int leader : kLeaders) {
            // Centred over the anchor, slid sideways to stay inside the image.
            const int x0 = std::clamp(ax - w / 2, 0, std::max(0, width - w));
            const Rect box{x0, ay - leader - h, x0 + w, ay - leader};
            const Rect line{ax - 1, ay - leader, ax + 2, ay - 1};
            if (box.y0 < 0 || box.x1 > width) break;  // higher does not fit either
            bool free = true;
            for (const Rect& t : taken)
                if (t.overlaps(box) || t.overlaps(line)) {
                    free = false;
                    break;
                }
            for (const LabelRequest& other : requests)
                if (free && &other != &r && (box.contains(other.anchor) || line.contains(other.anchor)))
                    free = false;
            if (!free) continue;
            taken.push_back(box);
            taken.push_back(line);
            out.push_back({r.index, r.anchor, box.x0, box.y0, box.x1, box.y1});
            break;
        }
    }
    return out;
}

}  // namespace terracast
