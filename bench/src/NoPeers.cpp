// openPeers without Embree 3: no peer is built, and the table says why.
#include <terracast/bench/Peer.h>

namespace terracast::bench {

Result<OpenedPeers> openPeers(const std::vector<std::string>& names, const Terrain&) {
    OpenedPeers opened;
    for (const std::string& name : names)
        if (!name.empty() && name != "none")
            opened.note = "not built: install libembree-dev and reconfigure";
    return opened;
}

}  // namespace terracast::bench
