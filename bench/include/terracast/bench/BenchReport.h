#pragma once
// The bench's output: one table (markdown, as BENCHMARKS.md quotes it) or JSON.

#include <string>
#include <vector>

#include <terracast/bench/BenchRun.h>

namespace terracast::bench {

/// The dataset the bench ran on, as the report's header describes it.
struct BenchDataset {
    std::vector<std::string> sources;
    int width = 0;  ///< samples
    int height = 0;
    double prepareSeconds = 0;
    bool cacheHit = false;
};

/// The header lines, the table of every row, its legend and, with both Earth models,
/// the round Earth's cost against the flat one's, camera by camera.
std::string benchTable(const BenchDataset& dataset, const BenchSetup& setup,
                       const BenchResults& results);

/// The same as one JSON document (indent 2).
std::string benchJson(const BenchDataset& dataset, const BenchSetup& setup,
                      const BenchResults& results);

}  // namespace terracast::bench
