// Reads a latlong probe, converts it to a vstrip cube and writes it.
//   probe_to_cube in.exr out.exr [face]
#include <cstdio>
#include <cstdlib>

#include <ibl/ibl.h>

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: probe_to_cube IN.exr OUT.exr [FACE]\n");
        return 2;
    }
    auto in = ibl::readImage(argv[1]);
    if (!in) {
        std::fprintf(stderr, "%s\n", in.error().message.c_str());
        return 1;
    }
    long long face = argc > 3 ? std::atoll(argv[3]) : 0;  // 0: keep the resolution
    auto cube = ibl::convert(in->image, ibl::Layout::latlong, ibl::Layout::vstrip, face);
    if (!cube) {
        std::fprintf(stderr, "%s: %s\n", argv[1], cube.error().message.c_str());
        return 1;
    }
    ibl::WriteOptions opt;
    opt.layout = ibl::Layout::vstrip;
    auto rep = ibl::writeImage(argv[2], *cube, opt);
    if (!rep) {
        std::fprintf(stderr, "%s\n", rep.error().message.c_str());
        return 1;
    }
    auto e0 = ibl::sphereIntegral(in->image, ibl::Layout::latlong);
    auto e1 = ibl::sphereIntegral(*cube, ibl::Layout::vstrip);
    std::printf("%s -> %s: %dx%d, energy %.6g -> %.6g\n", argv[1], argv[2], cube->width, cube->height, e0[1], e1[1]);
    return 0;
}
