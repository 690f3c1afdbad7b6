#pragma once

#include <CLI/CLI.hpp>

namespace terracast::app {

// Each subcommand registers its options and a callback that runs it.
void addInfoCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addSynthCommand(CLI::App& app);
void addBenchCommand(CLI::App& app);
void addOrthoCommand(CLI::App& app);
void addPickCommand(CLI::App& app);
void addViewCommand(CLI::App& app);
void addViewshedCommand(CLI::App& app);
void addLosCommand(CLI::App& app);

}  // namespace terracast::app
