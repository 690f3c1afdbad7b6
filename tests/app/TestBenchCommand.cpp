#include <string>

#include <catch2/catch.hpp>

#include "CliSupport.h"

using namespace terracast::test;

namespace {

/// The table rows of `output` (lines starting "| round |" or "| flat |") whose camera
/// column is `camera`.
int rowsOf(const std::string& output, const std::string& camera) {
    int n = 0;
    for (const char* earth : {"| round | ", "| flat | "})
        for (std::size_t p = output.find(earth + camera + " |"); p != std::string::npos;
             p = output.find(earth + camera + " |", p + 1))
            ++n;
    return n;
}

}  // namespace

TEST_CASE("bench --cameras times the cameras named and refuses others", "[cli][bench]") {
    const std::string base = "bench " + quote(samplePath()) +
                             " --no-cache --size 64x36 --frames 1 --modes grid --peers none";
    const auto some = runTerracast(base + " --cameras nadir,oblique");
    INFO(some.output);
    REQUIRE(some.exitCode == 0);
    CHECK(rowsOf(some.output, "oblique") == 2);  // a round and a flat row each
    CHECK(rowsOf(some.output, "nadir") == 2);
    CHECK(rowsOf(some.output, "overview") == 0);
    const auto all = runTerracast(base + " --earth flat");
    INFO(all.output);
    REQUIRE(all.exitCode == 0);
    CHECK(rowsOf(all.output, "overview") == 1);
    CHECK(rowsOf(all.output, "oblique") == 1);
    CHECK(rowsOf(all.output, "nadir") == 1);
    for (const char* bad : {"obliq", ","}) {
        const auto r = runTerracast(base + " --cameras '" + bad + "'");
        INFO(bad << "\n" << r.output);
        CHECK(r.exitCode == 1);
        CHECK(r.output.find("terracast: error: --cameras: ") != std::string::npos);
        CHECK(r.output.find("| flat |") == std::string::npos);
    }
}
