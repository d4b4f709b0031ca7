// `ibl bake`: one probe (cmd_bake.cpp executes bakePlan) and the batch form
// (cmd_bake_batch.cpp: a manifest of probes, one job each).
#pragma once
#include <string>

#include "ibl/bake.h"

namespace ibl::cli {

// What one bake does, as given on the command line or by a batch entry.
struct BakeRequest {
    std::string probe, engine, out;
    BakeOptions sizes;
    int threads = 0;      // ExecOptions::threads (0: every core)
    bool measure = false;  // --measure: the --report of every GGX level into the manifest
    bool quiet = false;
};

// The file whose presence marks a finished bake of a folder (written last).
inline constexpr const char* kBakeManifestName = "manifest.json";

// The engine named by `name`, or a usage error naming the nearest engine.
BakeEngine parseBakeEngineOption(const std::string& name);

// Bakes one probe into req.out (created when missing); the manifest is
// written last, after removing any earlier one first, so a folder holding a
// manifest is a finished bake. Throws CliError (one line naming the file).
// Prints the one summary line on stdout unless quiet.
void runBakeOne(const BakeRequest& req);

// The batch form (`--manifest FILE [--only N] [--jobs J]`).
int runBakeBatch(const std::string& manifest, int only, int jobs, int threads, bool measure, bool quiet);

}  // namespace ibl::cli
