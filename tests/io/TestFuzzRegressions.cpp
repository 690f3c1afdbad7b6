// Inputs the fuzzers found (fuzz/corpus/*/regression_*), replayed through the same
// code paths as their fuzz targets. Under scripts/sanitize address these are the
// checks that matter: each one crashed or hit undefined behaviour once.

#include <filesystem>

#include <catch2/catch.hpp>

#include <TestData.h>
#include <terracast/io/Dataset.h>

#include "../../fuzz/FuzzSupport.h"

using namespace terracast;
namespace fs = std::filesystem;

TEST_CASE("Fuzz regressions: DEM loader inputs open cleanly or fail naming the file") {
    const fs::path dir = fs::path(test::sourceDir()) / "fuzz" / "corpus" / "fuzz_dem_loader";
    int replayed = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        const std::string name = entry.path().filename().string();
        if (name.rfind("regression_", 0) != 0) continue;
        INFO(name);
        ++replayed;
        io::OpenOptions options;
        options.useCache = false;
        options.showProgress = false;
        auto dataset = io::Dataset::open({entry.path().string()}, options);
        if (!dataset) {
            CHECK(dataset.error().find(name) != std::string::npos);
            continue;
        }
        const io::DatasetInfo& info = dataset->info();
        fuzz::castTinyFrame(dataset->terrain(1.0), info.minHeight, info.maxHeight);
    }
    CHECK(replayed >= 2);
}
