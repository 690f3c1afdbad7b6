#pragma once

#include <string>
#include <vector>

#include <terracast/core/Result.h>

namespace terracast::io {

/// The identity of the files a dataset is made of, as a cache file records it.
struct SourceFingerprint {
    /// Canonical absolute paths of the sources, in the order given; a GDAL virtual
    /// path as given, with its archive's local container made canonical.
    std::vector<std::string> canonicalPaths;
    /// One line per file GDAL reads for the sources: each source, the sidecars
    /// beside it that exist (.aux.xml, .aux, .ovr, .msk, .prj, .hdr, world files)
    /// and, for a VRT, every member file (recursively) with its own sidecars:
    /// "path<TAB>size<TAB>mtime ns<TAB>ctime ns<TAB>inode"; then "GDAL <version>".
    /// A virtual file (GDAL's /vsizip/, /vsicurl/, ...) is "path<TAB>size<TAB>mtime s"
    /// as VSIStatL gives them, after its archive's local container (a line as
    /// above) and, on the network, with "<TAB>ETag=...;Last-Modified=..." from the
    /// server's headers.
    /// Changes when any of them is rewritten, touched, replaced (even by a file of
    /// the same size with its mtime restored: the ctime and inode move), appears or
    /// goes, or when GDAL is upgraded.
    std::string text;
};

/// Fingerprints `files` (stat, VSIStatL and VRT parsing only, no GDAL open). Fails
/// naming the file when a source is missing, a directory, or not a regular file (a
/// FIFO, socket or device would block or stream forever inside GDAL; an archive
/// behind /vsizip/ and the like is checked with stat(2) before GDAL reads it), or
/// when a sidecar or a VRT member is not a regular file.
Result<SourceFingerprint> fingerprintSources(const std::vector<std::string>& files);

}  // namespace terracast::io
