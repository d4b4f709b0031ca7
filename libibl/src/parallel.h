// Private: explicit parallel loops over rows (TBB), with thread count and
// progress from ExecOptions, and a serial path for small work.
#pragma once
#include <algorithm>
#include <atomic>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "ibl/exec.h"

namespace ibl::detail {

// Runs body(rowBegin, rowEnd) over [0, rows), in parallel unless the work is
// small or exec.threads == 1. costPerRow is a rough count of inner
// iterations, to decide the serial path and the grain.
template <class Body>
void parallelRows(int rows, double costPerRow, const ExecOptions& exec, Body&& body) {
    const bool serial = exec.threads == 1 || rows * costPerRow < 20000.0;
    std::atomic<int> done{0};
    auto run = [&](int b, int e) {
        body(b, e);
        if (exec.progress) exec.progress(double(done.fetch_add(e - b) + (e - b)) / rows);
    };
    if (serial) {
        const int chunk = std::max(1, rows / 64);
        for (int b = 0; b < rows; b += chunk) run(b, std::min(rows, b + chunk));
        return;
    }
    const int grain = std::max(1, static_cast<int>(std::min<double>(rows / 8.0, 4.0e5 / std::max(costPerRow, 1.0))));
    auto loop = [&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, rows, grain),
                          [&](const tbb::blocked_range<int>& r) { run(r.begin(), r.end()); });
    };
    if (exec.threads > 0) {
        tbb::task_arena arena(exec.threads);
        arena.execute(loop);
    } else {
        loop();
    }
}

// Runs body(j) for every row j in [0, rows): serially for threads == 1 or
// tiny inputs, else tbb::parallel_for inside an arena of exec.threads
// (0 = all). Progress is reported about 64 times, from whichever thread
// finishes a row.
template <class Body>
void parallelEachRow(int rows, const ExecOptions& exec, Body&& body) {
    std::atomic<int> done{0};
    const int step = std::max(1, rows / 64);
    auto row = [&](int j) {
        body(j);
        int d = done.fetch_add(1, std::memory_order_relaxed) + 1;
        if (exec.progress && (d % step == 0 || d == rows)) exec.progress(double(d) / rows);
    };
    if (exec.threads == 1 || rows < 4) {
        for (int j = 0; j < rows; ++j) row(j);
        return;
    }
    auto run = [&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, rows), [&](const tbb::blocked_range<int>& r) {
            for (int j = r.begin(); j < r.end(); ++j) row(j);
        });
    };
    if (exec.threads > 1) {
        tbb::task_arena arena(exec.threads);
        arena.execute(run);
    } else {
        run();
    }
}

}  // namespace ibl::detail
