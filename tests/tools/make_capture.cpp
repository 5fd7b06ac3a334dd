// roomsense_make_capture: writes a synthetic stereo capture for the tests.
// usage: roomsense_make_capture OUT_DIR [--frames N] [--size WxH] [--distorted] [--grey]
#include "tests/support/synthetic_capture.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

int main(int argc, char** argv) {
    roomsense::testing::SyntheticRig rig;
    std::string out;
    int frames = 10;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--frames" && i + 1 < argc) {
            frames = std::atoi(argv[++i]);
        } else if (a == "--size" && i + 1 < argc) {
            int w = 0, h = 0;
            if (std::sscanf(argv[++i], "%dx%d", &w, &h) != 2 || w < 16 || h < 16) {
                std::fprintf(stderr, "roomsense_make_capture: --size '%s': expected WxH\n", argv[i]);
                return 2;
            }
            rig.size = {w, h};
            rig.fx = rig.fy = 0.65 * w;
        } else if (a == "--distorted") {
            rig.distorted = true;
        } else if (a == "--grey") {
            rig.colour = false;
        } else if (!a.empty() && a[0] != '-' && out.empty()) {
            out = a;
        } else {
            std::fprintf(stderr,
                         "usage: roomsense_make_capture OUT_DIR [--frames N] [--size WxH] [--distorted] [--grey]\n");
            return 2;
        }
    }
    if (out.empty() || frames < 1) {
        std::fprintf(stderr,
                     "usage: roomsense_make_capture OUT_DIR [--frames N] [--size WxH] [--distorted] [--grey]\n");
        return 2;
    }
    std::string error;
    if (!roomsense::testing::write_capture(out, rig, frames, error)) {
        std::fprintf(stderr, "roomsense_make_capture: %s\n", error.c_str());
        return 1;
    }
    std::printf("%s: %d frames, %dx%d, %s, %s\n", out.c_str(), frames, rig.size.width, rig.size.height,
                rig.distorted ? "distorted" : "rectified", rig.colour ? "BGR" : "grey");
    return 0;
}
