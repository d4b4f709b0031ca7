// `ibl bake --manifest FILE [--only N] [--jobs J] [--threads T]`: many probes,
// one job each (docs/bake.md, "Batch").
//
// FILE: {"probes": [{"probe": P, "for": ENGINE, "out": DIR, "size": N,
// "skybox_size": N, "irradiance_size": N, "dfg_size": N}, ...]} (sizes
// optional; relative paths are relative to FILE's folder). The whole file is
// checked before any work: a bad entry is a one-line error naming FILE and
// the entry.
//
// An entry whose DIR holds manifest.json is finished and skipped (bakes
// write it last), so a rerun redoes exactly the failed and unfinished ones.
// --only N bakes entry N (0-based) in this process: what a scheduler runs
// per task (Slurm $SLURM_ARRAY_TASK_ID, Kubernetes $JOB_COMPLETION_INDEX,
// GNU Parallel {}). Without it every entry runs as a child process of
// this binary (`ibl bake P --for E DIR ... -q`), J at a time with T / J
// threads each, so a crash or failure of one probe cannot stop the
// others; each failure prints the child's one-line error, the others
// complete, and the exit status is 1 when any failed.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string_view>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "bake_run.h"
#include "cli_common.h"

extern char** environ;

namespace ibl::cli {
namespace {

namespace fs = std::filesystem;

struct BatchEntry {
    BakeRequest req;
    std::vector<std::string> sizeArgs;  // "--size", "256", ... for the child
};

// The manifest's entries, validated (throws CliError naming the file).
std::vector<BatchEntry> readBatch(const std::string& path) {
    std::ifstream f(path);
    if (!f) inputError(path + ": cannot read the batch manifest");
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(f);
    } catch (const nlohmann::json::exception& e) {
        inputError(path + ": not JSON (" + e.what() + ")");
    }
    if (!j.is_object() || !j.contains("probes") || !j["probes"].is_array())
        inputError(path + ": expected {\"probes\": [...]}");
    const fs::path base = fs::path(path).parent_path();
    auto resolve = [&](const std::string& p) { return fs::path(p).is_absolute() ? p : (base / p).lexically_normal().string(); };
    // the optional keys: an entry's sizes, as the single-probe options
    struct SizeKey {
        const char* key;
        const char* option;
    };
    static constexpr SizeKey kSizes[] = {
        {"size", "--size"}, {"skybox_size", "--skybox-size"}, {"irradiance_size", "--irradiance-size"},
        {"dfg_size", "--dfg-size"}};
    std::vector<BatchEntry> entries;
    for (std::size_t k = 0; k < j["probes"].size(); ++k) {
        const nlohmann::json& e = j["probes"][k];
        const std::string where = path + ": entry " + std::to_string(k);
        if (!e.is_object()) inputError(where + " is not an object");
        BatchEntry b;
        for (const char* key : {"probe", "for", "out"})
            if (!e.contains(key) || !e[key].is_string() || e[key].get<std::string>().empty())
                inputError(where + ": \"" + key + "\" (a non-empty string) is required");
        b.req.probe = resolve(e["probe"]);
        b.req.engine = e["for"];
        b.req.out = resolve(e["out"]);
        for (const auto& [key, value] : e.items()) {
            if (key == "probe" || key == "for" || key == "out") continue;
            const SizeKey* size = nullptr;
            for (const SizeKey& known : kSizes)
                if (key == known.key) size = &known;
            if (!size)
                inputError(where + ": unknown key \"" + key +
                           "\" (expected probe, for, out, size, skybox_size, irradiance_size, dfg_size)");
            if (!value.is_number_integer() || value.get<long long>() < 1)
                inputError(where + ": \"" + key + "\" must be a positive integer");
            const long long n = value.get<long long>();
            BakeOptions& o = b.req.sizes;
            const std::string_view name = size->key;
            if (name == "size") o.specularSize = n;
            if (name == "skybox_size") o.skyboxSize = n;
            if (name == "irradiance_size") o.irradianceSize = n;
            if (name == "dfg_size") o.dfgSize = static_cast<int>(std::min<long long>(n, INT_MAX));
            b.sizeArgs.push_back(size->option);
            b.sizeArgs.push_back(std::to_string(n));
        }
        auto engine = parseBakeEngine(b.req.engine);
        if (!engine) {
            try {
                (void)parseBakeEngineOption(b.req.engine);
            } catch (const CliError& err) {
                inputError(where + ": " + err.what());
            }
        }
        if (auto plan = bakePlan(*engine, b.req.sizes); !plan) inputError(where + ": " + plan.error().message);
        entries.push_back(std::move(b));
    }
    return entries;
}

bool finished(const BakeRequest& r) {
    std::error_code ec;
    return fs::is_regular_file(fs::path(r.out) / kBakeManifestName, ec);
}

std::string selfPath() {
    char buf[PATH_MAX];
    const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
    if (n <= 0) inputError("cannot find this program's path (/proc/self/exe)");
    return std::string(buf, static_cast<std::size_t>(n));
}

pid_t spawnEntry(const std::string& self, const BatchEntry& b, int threads, bool measure) {
    std::vector<std::string> args = {self, "bake", b.req.probe, "--for", b.req.engine, b.req.out,
                                      "--threads", std::to_string(threads), "-q"};
    args.insert(args.end(), b.sizeArgs.begin(), b.sizeArgs.end());
    if (measure) args.push_back("--measure");
    std::vector<char*> argv;
    for (std::string& s : args) argv.push_back(s.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return -1;
    return pid;
}

}  // namespace

int runBakeBatch(const std::string& manifest, int only, int jobs, int threads, bool measure, bool quiet) {
    const std::vector<BatchEntry> entries = readBatch(manifest);
    const int count = static_cast<int>(entries.size());
    auto label = [&](int k) {
        return "[" + std::to_string(k) + "/" + std::to_string(count) + "] " + entries[k].req.probe + " -> " +
               entries[k].req.out + " (" + entries[k].req.engine + ")";
    };
    if (only >= 0) {
        if (only >= count)
            usageError("--only " + std::to_string(only) + ": " + manifest + " has " + std::to_string(count) +
                       " entries (0 to " + std::to_string(count - 1) + ")");
        if (finished(entries[only].req)) {
            if (!quiet) std::printf("ibl bake: %s: skipped (finished)\n", label(only).c_str());
            return kExitOk;
        }
        BakeRequest r = entries[only].req;
        r.threads = threads;
        r.measure = measure;
        r.quiet = quiet;
        runBakeOne(r);
        return kExitOk;
    }
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const int perJob = threads > 0 ? threads : std::max(1, cores / jobs);
    const std::string self = selfPath();
    const auto t0 = std::chrono::steady_clock::now();
    std::map<pid_t, std::pair<int, std::chrono::steady_clock::time_point>> running;
    int next = 0, baked = 0, skipped = 0, failed = 0;
    while (next < count || !running.empty()) {
        while (next < count && static_cast<int>(running.size()) < jobs) {
            const int k = next++;
            if (finished(entries[k].req)) {
                ++skipped;
                if (!quiet) std::printf("ibl bake: %s: skipped (finished)\n", label(k).c_str());
                continue;
            }
            const pid_t pid = spawnEntry(self, entries[k], perJob, measure);
            if (pid < 0) {
                ++failed;
                std::fprintf(stderr, "ibl bake: %s: cannot start a process\n", label(k).c_str());
                continue;
            }
            running[pid] = {k, std::chrono::steady_clock::now()};
        }
        if (running.empty()) break;
        int status = 0;
        const pid_t pid = waitpid(-1, &status, 0);
        if (pid < 0) break;
        auto it = running.find(pid);
        if (it == running.end()) continue;
        const auto [k, started] = it->second;
        running.erase(it);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
            ++baked;
            if (!quiet) std::printf("ibl bake: %s: baked in %.2f s\n", label(k).c_str(), s);
        } else {
            ++failed;
            // the child printed its one-line error; a signal has none
            if (WIFSIGNALED(status))
                std::fprintf(stderr, "ibl bake: %s: killed by signal %d\n", label(k).c_str(), WTERMSIG(status));
            if (!quiet) std::printf("ibl bake: %s: failed\n", label(k).c_str());
        }
        std::fflush(stdout);
    }
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!quiet)
        std::printf("ibl bake: %s: %d baked, %d skipped, %d failed in %.2f s (%d at a time, %d threads each)\n",
                    manifest.c_str(), baked, skipped, failed, total, jobs, perJob);
    return failed > 0 ? kExitFailure : kExitOk;
}

}  // namespace ibl::cli
