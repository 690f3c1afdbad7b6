// terracast: GIS terrain visualization by GPU-assisted CPU ray casting.
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>

#include <CLI/CLI.hpp>

#include <terracast/io/TempRegistry.h>

#include "Commands.h"
#include "Options.h"

int main(int argc, char** argv) {
    // Past a file size limit (ulimit -f) writes must fail with EFBIG, which the cache
    // and image writers report, instead of SIGXFSZ killing the process mid-write.
    std::signal(SIGXFSZ, SIG_IGN);
    // SIGINT, SIGTERM and SIGHUP remove the temporaries of the outputs and caches
    // being written, then end the process as the signal would have.
    terracast::io::installSignalCleanup();
    CLI::App app{"terracast: explore real elevation data with an exact terrain ray caster"};
    app.require_subcommand(1);
    terracast::app::addInfoCommand(app);
    terracast::app::addRenderCommand(app);
    terracast::app::addSynthCommand(app);
    terracast::app::addBenchCommand(app);
    terracast::app::addOrthoCommand(app);
    terracast::app::addPickCommand(app);
    terracast::app::addViewshedCommand(app);
    terracast::app::addLosCommand(app);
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
    // What went to stdout (info --json, pick, the paths written) must have arrived:
    // `> /dev/full` is an error, not a success with nothing written.
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
        const int e = errno;
        std::fprintf(stderr, "terracast: error: stdout: cannot write: %s\n",
                     e ? std::strerror(e) : "write error");
        return 1;
    }
    return 0;
}
