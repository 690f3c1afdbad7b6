#pragma once
// The names over a view (issue 14): --labels FILE (an OGR point layer) and --peaks
// PROMINENCE (summits of the DEM), drawn where the camera sees the point. One
// implementation for `render` (ViewAnnotations) and `view` (the render worker).

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/Labels.h>
#include <terracast/core/Shading.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/Visibility.h>
#include <terracast/core/World.h>
#include <terracast/io/LabelText.h>

namespace terracast::app {

/// --labels, --label-field, --peaks, --label-size.
struct LabelOptions {
    std::string labels;  ///< an OGR point layer
    std::string labelField = "name";
    double peaksProminence = 0;  ///< --peaks: summits of the DEM with this prominence (m)
    int labelSizePx = 14;

    void add(CLI::App& cmd);
    /// A --peaks that is not more than 0 counts, so that ViewLabels refuses it.
    bool any() const { return !labels.empty() || peaksProminence != 0; }
};

/// The points a view names, read (--labels) and found (--peaks) once; each frame
/// then labels those its camera sees (pointsInView: a clear line of sight over the
/// exact surface), placed without overlaps (placeLabels).
class ViewLabels {
  public:
    /// A point to label, on the surface.
    struct Place {
        glm::dvec2 grid{0.0};  ///< sample coordinates on the DEM's grid
        double elevation = 0;  ///< of the surface there, DEM unit (not exaggerated)
        double lonDeg = 0, latDeg = 0;
        std::string text;
    };
    /// What one draw found and labelled.
    struct Drawn {
        std::vector<SeenPoint> seen;  ///< the places the camera sees (index: into places())
        std::vector<LabelBox> boxes;  ///< those labelled (the rest found no room)
    };

    /// Reads the point file, finds the peaks on `terrain` and loads the font. Points
    /// off the DEM or over holes are dropped. Throws UserError (one line naming the
    /// file or option) for a bad option, an unreadable or empty point file, a missing
    /// name field or no font.
    ViewLabels(const LabelOptions& options, const Terrain& terrain, const World& world);

    const std::vector<Place>& places() const { return _places; }

    /// Labels the places `camera` sees in `image`, shaded through `terrain` (at any
    /// exaggeration; its heights are the constructor's) and its `world`. Text is
    /// --label-size times `scale` (a frame cast at reduced resolution: its pixels
    /// per full-resolution pixel). Thread-safe: const, no shared state.
    Drawn draw(RgbImage& image, const Terrain& terrain, const World& world, const Camera& camera,
               double scale = 1.0) const;

  private:
    LabelOptions _options;
    std::vector<Place> _places;
    std::optional<HoleTiles> _holes;  ///< of the heights: the sight lines' hole test
    std::optional<io::LabelFont> _font;
};

}  // namespace terracast::app
