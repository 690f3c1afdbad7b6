#include <terracast/bench/BenchReport.h>

#include <cstdarg>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace terracast::bench {

namespace {

/// printf onto the end of `out`.
__attribute__((format(printf, 2, 3))) void appendf(std::string& out, const char* format, ...) {
    va_list args;
    va_start(args, format);
    va_list copy;
    va_copy(copy, args);
    const int n = std::vsnprintf(nullptr, 0, format, copy);
    va_end(copy);
    if (n > 0) {
        const std::size_t at = out.size();
        out.resize(at + std::size_t(n) + 1);
        std::vsnprintf(out.data() + at, std::size_t(n) + 1, format, args);
        out.resize(at + std::size_t(n));
    }
    va_end(args);
}

}  // namespace

std::string benchJson(const BenchDataset& dataset, const BenchSetup& setup,
                      const BenchResults& results) {
    nlohmann::json j;
    j["dataset"] = dataset.sources;
    j["size"] = {dataset.width, dataset.height};
    j["image"] = {setup.width, setup.height};
    j["frames"] = setup.frames;
    j["gpu"] = results.gpuSummary;
    j["prepare_seconds"] = dataset.prepareSeconds;
    j["rss_mib"] = results.rssMiB;
    j["peak_rss_mib"] = results.peakMiB;
    j["peak_rss_with_peers_mib"] = results.peakWithPeersMiB;
    for (const PeerSummary& p : results.peers)
        j["peers"].push_back({{"name", p.name},
                              {"build_seconds", p.buildSeconds},
                              {"embree_mib", p.allocatedMiB},
                              {"rss_mib", p.rssMiB},
                              {"note", p.note}});
    for (const BenchRow& r : results.rows)
        j["rows"].push_back({{"earth", r.earth},
                             {"camera", r.camera},
                             {"mode", r.mode},
                             {"frame_ms", r.frameMs},
                             {"gpu_ms", r.gpuMs},
                             {"cut_ms", r.cutMs},
                             {"cast_ms", r.castMs},
                             {"cast_alone_ms", r.castAloneMs},
                             {"paired_speedup", r.pairedSpeedup},
                             {"mrays_per_s", r.mrays},
                             {"cells_per_ray", r.cellsPerRay},
                             {"nodes_per_ray", r.nodesPerRay},
                             {"sky_skipped_percent", r.skyPercent},
                             {"boxes", r.boxes},
                             {"speedup_vs_grid", r.speedup},
                             {"agree", r.agree}});
    return j.dump(2) + "\n";
}

std::string benchTable(const BenchDataset& dataset, const BenchSetup& setup,
                       const BenchResults& results) {
    std::string out;
    appendf(out, "dataset: %s%s, %d x %d samples; image %dx%d; median of %d frames\n",
            dataset.sources.front().c_str(), dataset.sources.size() > 1 ? " (+more)" : "",
            dataset.width, dataset.height, setup.width, setup.height, setup.frames);
    appendf(out, "prepare %.3f s (%s), memory %.0f MiB resident, %.0f MiB peak%s%s\n",
            dataset.prepareSeconds, dataset.cacheHit ? "cache mapped" : "built", results.rssMiB,
            results.peakMiB,
            results.gpuSummary.empty() ? "" : "; gpu: ", results.gpuSummary.c_str());
    for (const PeerSummary& p : results.peers) {
        if (!p.note.empty())
            appendf(out, "%s: %s\n", p.name.c_str(), p.note.c_str());
        else
            appendf(out,
                    "%s: build %.2f s, %.0f MiB allocated by Embree, %.0f MiB resident with "
                    "it\n",
                    p.name.c_str(), p.buildSeconds, p.allocatedMiB, p.rssMiB);
    }
    if (!results.peers.empty())
        appendf(out, "peak resident memory with peers: %.0f MiB\n", results.peakWithPeersMiB);
    out +=
        "| earth | camera | mode | frame ms | GPU pass ms | cut ms | CPU cast ms | "
        "CPU cast alone ms | Mrays/s | cells/ray | cells/pixel | nodes/ray | sky skipped | "
        "boxes | speedup vs grid | agree | raster+pyramid faster, paired |\n";
    out += "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const BenchRow& r : results.rows) {
        char speedup[32] = "-", agree[32] = "-";
        if (r.speedup > 0) std::snprintf(speedup, sizeof speedup, "%.2fx", r.speedup);
        if (r.agree >= 0) std::snprintf(agree, sizeof agree, "%.3f %%", 100.0 * r.agree);
        char paired[32] = "-";
        if (r.pairedSpeedup > 0) std::snprintf(paired, sizeof paired, "%.2fx", r.pairedSpeedup);
        if (r.peer())
            appendf(out,
                    "| %s | %s | %s | %.1f | - | - | %.1f | %.1f | %.2f | - | - | - | - | - | "
                    "%s | %s | %s |\n",
                    r.earth.c_str(), r.camera.c_str(), r.mode.c_str(), r.frameMs, r.castMs,
                    r.castAloneMs, r.mrays, speedup, agree, paired);
        else
            appendf(
                out,
                "| %s | %s | %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.2f | %.2f | %.2f | %.2f | "
                "%.1f %% | %zu | %s | %s | - |\n",
                r.earth.c_str(), r.camera.c_str(), r.mode.c_str(), r.frameMs, r.gpuMs, r.cutMs,
                r.castMs, r.castAloneMs, r.mrays, r.cellsPerRay, r.cellsPerPixel, r.nodesPerRay,
                r.skyPercent, r.boxes, speedup, agree);
    }
    out +=
        "cut ms: CPU time of the GPU pass's thread choosing and uploading the boxes (median); "
        "agree: pixels whose hit/sky class and distance (within 1e-4 relative) equal "
        "the first mode's; CPU cast alone: the raster modes' start distances cast again "
        "with no GPU pass (here llvmpipe, on the same cores) running beside the cast;\n"
        "raster+pyramid faster, paired: median over frames of the peer's frame ms over "
        "raster+pyramid's cast alone timed right after it\n";
    // The round Earth's cost: its rows against the flat Earth's, camera by camera.
    bool header = false;
    for (const BenchRow& r : results.rows) {
        if (r.earth != "round" || r.peer()) continue;
        for (const BenchRow& f : results.rows) {
            if (f.earth != "flat" || f.camera != r.camera || f.mode != r.mode) continue;
            if (!header) {
                out +=
                    "\n| camera | mode | round / flat, CPU cast alone | round / flat, frame "
                    "| cells/ray round, flat |\n|---|---|---:|---:|---:|\n";
                header = true;
            }
            appendf(out, "| %s | %s | %.3f | %.3f | %.2f, %.2f |\n", r.camera.c_str(),
                    r.mode.c_str(), r.castAloneMs / f.castAloneMs, r.frameMs / f.frameMs,
                    r.cellsPerRay, f.cellsPerRay);
        }
    }
    return out;
}

}  // namespace terracast::bench
