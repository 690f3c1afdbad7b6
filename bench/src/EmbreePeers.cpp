// openPeers with Embree 3 (built when it is installed).
#include <terracast/bench/EmbreePeer.h>
#include <terracast/bench/Peer.h>

namespace terracast::bench {

namespace {

class EmbreePeerScene final : public PeerScene {
  public:
    explicit EmbreePeerScene(std::unique_ptr<EmbreeScene> scene) : _scene(std::move(scene)) {}
    std::vector<std::string> queries() const override {
        return {toString(EmbreeQuery::Single), toString(EmbreeQuery::Packet8)};
    }
    std::vector<float> castFrame(const Camera& camera, std::size_t query) const override {
        return _scene->castFrame(camera, query == 0 ? EmbreeQuery::Single : EmbreeQuery::Packet8);
    }
    double buildSeconds() const override { return _scene->buildSeconds(); }
    double allocatedBytes() const override { return _scene->embreeBytes(); }

  private:
    std::unique_ptr<EmbreeScene> _scene;
};

}  // namespace

Result<OpenedPeers> openPeers(const std::vector<std::string>& names, const Terrain& terrain) {
    OpenedPeers opened;
    for (const std::string& name : names) {
        if (name.empty() || name == "none") continue;
        EmbreeGeometry geometry;
        if (name == "embree-grid")
            geometry = EmbreeGeometry::Grid;
        else if (name == "embree-triangles")
            geometry = EmbreeGeometry::Triangles;
        else
            return Result<OpenedPeers>::failure("--peers: unknown peer '" + name +
                                                "' (embree-grid, embree-triangles or none)");
        Peer peer;
        peer.name = "embree " + std::string(toString(geometry));
        peer.estimatedBytes = estimatedEmbreeBytes(terrain, geometry);
        peer.build = [&terrain, geometry]() -> Result<std::unique_ptr<PeerScene>> {
            auto scene = EmbreeScene::build(terrain, geometry);
            if (!scene) return Result<std::unique_ptr<PeerScene>>::failure(scene.error());
            return Result<std::unique_ptr<PeerScene>>(
                std::make_unique<EmbreePeerScene>(std::move(scene).value()));
        };
        opened.peers.push_back(std::move(peer));
    }
    return opened;
}

}  // namespace terracast::bench
