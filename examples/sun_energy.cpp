// Synthesizes a sun-and-sky probe in memory, converts it to every layout and
// prints how much of the energy each conversion keeps. Exits 1 if any loses
// more than 0.1%. Built against ibl::core alone: no file, no OpenEXR.
#include <cmath>
#include <cstdio>

#include <ibl/core.h>

int main() {
    auto probe = ibl::synthesize(ibl::SynthKind::sunsky, ibl::synthDefaults(ibl::SynthKind::sunsky),
                                 ibl::Layout::latlong, 2048);
    if (!probe) {
        std::fprintf(stderr, "%s\n", probe.error().message.c_str());
        return 1;
    }
    double e0 = ibl::sphereIntegral(*probe, ibl::Layout::latlong)[1];
    int bad = 0;
    for (ibl::Layout to : ibl::kAllLayouts) {
        auto out = ibl::convert(*probe, ibl::Layout::latlong, to, ibl::isCubeLayout(to) ? 64 : 256);
        if (!out) return 1;
        double e1 = ibl::sphereIntegral(*out, to)[1];
        std::printf("%-10s energy %+.4f%%\n", ibl::layoutName(to), 100 * (e1 / e0 - 1));
        bad += std::fabs(e1 / e0 - 1) > 1e-3;
    }
    return bad ? 1 : 0;
}
