// terracast: GIS terrain visualization by GPU-assisted CPU ray casting.
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <terracast/io/TempRegistry.h>

#include "Commands.h"
#include "Options.h"

namespace {

std::size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
            diagonal = up;
        }
    }
    return row[b.size()];
}

/// "did you mean --X?" for an option the (sub)command does not know, or empty.
std::string suggestion(const CLI::App& app, const std::string& message) {
    const CLI::App* cmd = &app;
    for (const CLI::App* sub : app.get_subcommands()) cmd = sub;
    std::string best;
    std::size_t bestDistance = 4;  // at most three edits away
    std::istringstream words(message);
    for (std::string word; words >> word;) {
        if (word.rfind("--", 0) != 0) continue;
        const std::string given = word.substr(0, word.find('='));
        for (const CLI::Option* option : cmd->get_options()) {
            for (const std::string& name : option->get_lnames()) {
                const std::string known = "--" + name;
                const std::size_t d = editDistance(given, known);
                if (d > 0 && d < bestDistance) bestDistance = d, best = known;
            }
        }
    }
    return best.empty() ? std::string() : "did you mean " + best + "?";
}

}  // namespace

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
        // --help is a success; every other parse error exits 1 as the README promises.
        const int code = app.exit(e);
        if (code == 0) return 0;
        if (const std::string hint = suggestion(app, e.what()); !hint.empty())
            std::fprintf(stderr, "terracast: %s\n", hint.c_str());
        return 1;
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
