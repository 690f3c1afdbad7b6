// terracast los: is one point visible from another, where the line first meets the
// terrain, its least clearance over the ground, and (with --frequency) how much of
// the first Fresnel zone is clear (issue 14). The same sight line as `viewshed`'s
// (Visibility.h).
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include <terracast/core/Visibility.h>
#include <terracast/io/MappedFile.h>
#include <terracast/io/TextFile.h>

#include "Commands.h"
#include "Observers.h"
#include "Options.h"

namespace terracast::app {

namespace {

struct LosOptions {
    DatasetOptions dataset;
    EarthOptions earth;
    std::string from, to;
    double frequencyMhz = 0.0;
    std::string profileCsv;
    bool json = false;
};

Observer parseEnd(const std::string& text, const std::string& option, const io::Dataset& dataset,
                  const Terrain& terrain, const World& world) {
    const auto v = parseNumbers(text, option);
    if (v.size() != 2 && v.size() != 3)
        throw UserError{option + " '" + text +
                        "': expected LAT,LON or LAT,LON,HEIGHT (metres above the ground)"};
    return placeObserver(dataset, terrain, world, v[0], v[1], v.size() == 3 ? v[2] : 0.0,
                         option + " '" + text + "'");
}

constexpr double kSpeedOfLight = 299792458.0;  // m/s

using Json = nlohmann::ordered_json;

void run(const LosOptions& o) {
    if (!(o.frequencyMhz >= 0.0 && o.frequencyMhz < 1e7))
        throw UserError{"--frequency must be a frequency in MHz, more than 0"};
    const EarthModel earth = o.earth.model();
    const io::Dataset dataset = o.dataset.open();
    const Terrain terrain = dataset.terrain(1.0, earth);
    const World world = dataset.world(terrain);
    const Observer a = parseEnd(o.from, "--from", dataset, terrain, world);
    const Observer b = parseEnd(o.to, "--to", dataset, terrain, world);
    const auto pa = pointAboveGround(terrain, world, a.grid, a.heightMeters);
    const auto pb = pointAboveGround(terrain, world, b.grid, b.heightMeters);
    if (!pa || !pb) throw UserError{"--from/--to: a point over a hole of the DEM"};
    if (glm::length(*pb - *pa) < 1e-3) throw UserError{"--from and --to are the same point"};

    const HoleTiles holes(terrain.heights);
    const SightLine line(terrain, holes, world, *pa, *pb);
    TraversalStats stats;
    const auto hit = line.obstruction(stats);
    const std::vector<SightProfilePoint> profile = line.profile();

    // The least clearance over the ground between the ends, and the Fresnel zone's.
    const double length = line.lengthMeters();
    const double wavelength = o.frequencyMhz > 0 ? kSpeedOfLight / (o.frequencyMhz * 1e6) : 0.0;
    const SightClearance c = sightClearance(profile, length, wavelength);
    const double clearance = c.meters, clearanceAt = c.atMeters;
    const double fresnel = c.fresnelFraction, fresnelAt = c.fresnelAtMeters;
    const bool anyInterior = std::isfinite(clearance);

    Json out = Json::object();
    out["from"] = {{"lat", a.latDeg}, {"lon", a.lonDeg}, {"height_above_ground", a.heightMeters}};
    out["to"] = {{"lat", b.latDeg}, {"lon", b.lonDeg}, {"height_above_ground", b.heightMeters}};
    out["earth"] = earth.round ? "round" : "flat";
    if (earth.round) out["refraction"] = earth.refraction;
    out["distance"] = length;
    out["visible"] = !hit.has_value();
    if (hit) {
        const glm::dvec3 g = world.lonLatHeightFromWorld(world.worldFromGrid(hit->grid));
        out["obstruction"] = {{"lat", g.y},
                              {"lon", g.x},
                              {"elevation", hit->grid.z},
                              {"distance", hit->distanceMeters}};
    }
    if (anyInterior) {
        out["clearance"] = clearance;
        out["clearance_distance"] = clearanceAt;
    }
    if (wavelength > 0 && anyInterior) {
        out["frequency_mhz"] = o.frequencyMhz;
        out["fresnel_clear_percent"] = 100.0 * fresnel;
        out["fresnel_distance"] = fresnelAt;
    }

    if (!o.profileCsv.empty()) {
        std::ostringstream csv;
        csv.precision(10);
        csv << "distance,lon,lat,line_height,terrain_height,clearance\n";
        for (const SightProfilePoint& p : profile) {
            const double terrainZ = std::isnan(p.terrainHeight) ? 0.0 : p.terrainHeight;
            const glm::dvec3 g = world.lonLatHeightFromWorld(
                world.worldFromGrid(glm::dvec3(p.grid, terrainZ)));
            csv << p.distanceMeters << ',' << g.x << ',' << g.y << ',' << p.lineHeight << ',';
            if (std::isnan(p.terrainHeight))
                csv << ",\n";
            else
                csv << p.terrainHeight << ',' << p.lineHeight - p.terrainHeight << '\n';
        }
        if (auto ok = io::writeTextFile(o.profileCsv, csv.str(), "the profile"); !ok)
            throw UserError{ok.error()};
    }
    if (auto ok = io::checkMappedFiles(); !ok) throw UserError{ok.error()};

    if (o.json) {
        std::printf("%s\n", out.dump(2).c_str());
        return;
    }
    std::printf("%s: %s from %s over %.1f m\n", b.name.c_str(), hit ? "hidden" : "visible",
                a.name.c_str(), length);
    if (hit) {
        const auto& h = out["obstruction"];
        std::printf("first obstruction: lat %.6f lon %.6f, elevation %.1f m, %.1f m from the "
                    "observer\n",
                    h["lat"].get<double>(), h["lon"].get<double>(), h["elevation"].get<double>(),
                    h["distance"].get<double>());
    }
    if (anyInterior)
        std::printf("least clearance over the ground: %.2f m, %.1f m from the observer\n",
                    clearance, clearanceAt);
    if (wavelength > 0 && anyInterior)
        std::printf("first Fresnel zone at %.1f MHz: %.0f%% clear at worst (%.1f m from the "
                    "observer)\n",
                    o.frequencyMhz, 100.0 * fresnel, fresnelAt);
}

}  // namespace

void addLosCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "los",
        "line of sight between two points: visible or not, the first obstruction, the least "
        "clearance, the Fresnel zone (text or JSON)");
    auto o = std::make_shared<LosOptions>();
    o->dataset.add(*cmd);
    o->earth.add(*cmd);
    cmd->add_option("--from", o->from, "LAT,LON[,HEIGHT]: the observer, height above the ground")
        ->required();
    cmd->add_option("--to", o->to, "LAT,LON[,HEIGHT]: the target, height above the ground")
        ->required();
    cmd->add_option("--frequency", o->frequencyMhz,
                    "radio frequency in MHz: report the first Fresnel zone's clearance");
    cmd->add_option("--profile", o->profileCsv,
                    "write the line's profile over the terrain as CSV (distance, lon, lat, line "
                    "height, terrain height, clearance)");
    cmd->add_flag("--json", o->json, "print the result as JSON");
    cmd->callback([o] { run(*o); });
}

}  // namespace terracast::app
