#include <memory>

#include <terracast/io/SynthDem.h>

#include "Commands.h"
#include "Options.h"

namespace terracast::app {

void addSynthCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "synth", "generate a deterministic procedural DEM as a GeoTIFF (UTM 32N, Int16)");
    auto options = std::make_shared<io::SynthOptions>();
    auto output = std::make_shared<std::string>();
    cmd->add_option("--size", options->size, "samples per side")->capture_default_str();
    cmd->add_option("--seed", options->seed, "noise seed")->capture_default_str();
    cmd->add_option("--cell", options->cellMeters, "metres per sample")->capture_default_str();
    cmd->add_option("-o,--output", *output, "output GeoTIFF")->required();
    cmd->callback([options, output] {
        if (!(options->cellMeters > 0.0 && options->cellMeters < 1e5))
            throw UserError{"--cell must be in (0, 100000) metres"};
        if (auto status = io::writeSynthDem(*output, *options); !status)
            throw UserError{status.error()};
        std::printf("%s\n", output->c_str());
    });
}

}  // namespace terracast::app
