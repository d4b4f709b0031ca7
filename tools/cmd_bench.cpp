// `ibl bench BENCH ...`: benchmarks that write their measurements to a folder
// (not tests; `make bench` runs them). Each bench is a sub-subcommand in its
// own file: `integrate` (cmd_bench_integrate.cpp) and, with the GL front
// end, `render` (cmd_bench_render.cpp); the helpers they share are
// bench_common.h and, for error_vs_time.png, bench_plot.h.
//
// Registration (the subcommand table of main.cpp): declare
//   Action setupBench(CLI::App& sub);
// in cli_common.h and add to kSubcommands
//   {"bench", "benchmarks: integrate (error versus time of the integrators)", setupBench},
#include <functional>
#include <string>

#include "bench_common.h"
#include "cli_common.h"

namespace ibl::cli {

// Each bench adds its subcommand and options; its action returns -1 when it
// was not the one parsed.
Action setupBench(CLI::App& sub) {
    sub.require_subcommand(1);
    const std::function<int()> integrate = addBenchIntegrate(sub);
#ifdef IBL_HAVE_GL
    const std::function<int()> render = addBenchRender(sub);
    const char* const expected = "integrate, render";
#else
    const std::function<int()> render = [] { return -1; };
    const char* const expected = "integrate";
#endif
    return [integrate, render, expected] {
        if (const int rc = integrate(); rc >= 0) return rc;
        if (const int rc = render(); rc >= 0) return rc;
        usageError(std::string("no bench given (expected: ") + expected + ")");
    };
}

}  // namespace ibl::cli
