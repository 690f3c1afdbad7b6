#pragma once
// What render draws over a shaded view (issue 14): --viewshed-from tints what an
// observer sees, --labels / --peaks name the points the camera sees (ViewLabels.h,
// shared with the viewer), --labels-out lists them as GeoJSON.

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <glm/glm.hpp>

#include <terracast/core/Camera.h>
#include <terracast/core/FrameCast.h>
#include <terracast/core/Shading.h>
#include <terracast/core/Terrain.h>
#include <terracast/core/Visibility.h>
#include <terracast/core/World.h>
#include <terracast/io/Dataset.h>
#include <terracast/io/OutputSet.h>

#include "ViewLabels.h"

namespace terracast::app {

struct AnnotationOptions {
    std::string viewshedFrom;  ///< LAT,LON[,HEIGHT above the ground]
    LabelOptions labels;       ///< --labels, --label-field, --peaks, --label-size
    std::string labelsOut;     ///< GeoJSON of the labelled points

    void add(CLI::App& cmd);
    bool any() const { return !viewshedFrom.empty() || labels.any(); }
};

/// The annotations of one render, prepared once for all its frames.
class ViewAnnotations {
  public:
    /// @attention dataset and viewTerrain outlive it. Throws UserError for bad options.
    ViewAnnotations(const AnnotationOptions& options, const io::Dataset& dataset,
                    const Terrain& viewTerrain, const World& viewWorld);
    /// Tints and labels `image` (shaded from `hits` through `camera`); with
    /// --labels-out, stages the list of labelled points for `outputs`. Prints a
    /// summary line to stderr.
    void apply(RgbImage& image, const Camera& camera, const HitBuffer& hits,
               io::OutputSet* outputs);

  private:
    AnnotationOptions _options;
    const io::Dataset& _dataset;
    const Terrain& _viewTerrain;
    const World& _viewWorld;
    Terrain _real;  ///< exaggeration 1: sight lines are real geometry
    std::optional<World> _realWorld;
    std::optional<glm::dvec3> _observer;  ///< --viewshed-from, in the real world
    std::optional<ViewLabels> _labels;    ///< --labels / --peaks
};

}  // namespace terracast::app
