// terracast: GIS terrain visualization by GPU-assisted CPU ray casting.
#include <csignal>
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "Commands.h"
#include "Options.h"

int main(int argc, char** argv) {
    // Past a file size limit (ulimit -f) writes must fail with EFBIG, which the cache
    // and image writers report, instead of SIGXFSZ killing the process mid-write.
    std::signal(SIGXFSZ, SIG_IGN);
    CLI::App app{"terracast: explore real elevation data with an exact terrain ray caster"};
    app.require_subcommand(1);
    terracast::app::addInfoCommand(app);
    terracast::app::addRenderCommand(app);
    terracast::app::addSynthCommand(app);
    terracast::app::addBenchCommand(app);
    terracast::app::addOrthoCommand(app);
    terracast::app::addPickCommand(app);
#ifdef TERRACAST_HAVE_GPU
    terracast::app::addViewCommand(app);
#endif
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const terracast::app::UserError& e) {
        std::fprintf(stderr, "terracast: error: %s\n", e.message.c_str());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "terracast: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
