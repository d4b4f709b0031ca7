// Execution options shared by every heavy call: threads and progress.
#pragma once
#include <functional>

namespace ibl {

struct ExecOptions {
    int threads = 0;  // 0 = all hardware threads; 1 = serial
    // Called from the calling thread or a worker with the done fraction in
    // [0, 1]; must be thread-safe and cheap. Empty = no progress.
    std::function<void(double)> progress;
};

}  // namespace ibl
