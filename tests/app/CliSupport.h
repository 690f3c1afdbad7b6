#pragma once
// Runs the built terracast binary and captures what it prints.

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <string>

#include "TestData.h"

namespace terracast::test {

struct CommandResult {
    int exitCode = -1;
    std::string output;  ///< stdout and stderr together
};

/// Runs `terracast ARGS` through the shell (ARGS already quoted as needed), with
/// `environment` ("NAME=value ...") set for it.
inline CommandResult runTerracast(const std::string& args, const std::string& environment = "") {
    std::string cmd = environment;
    cmd += " '";
    cmd += terracastBinary();
    cmd += "' ";
    cmd += args;
    cmd += " 2>&1";
    CommandResult r;
    FILE* pipe = popen(cmd.c_str(), "r");
    REQUIRE(pipe);
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), int(buf.size()), pipe)) r.output += buf.data();
    const int status = pclose(pipe);
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return r;
}

inline std::string quote(const std::string& s) { return "'" + s + "'"; }

inline std::string samplePath() { return sourceDir() + "/samples/alpine_512.tif"; }

}  // namespace terracast::test
