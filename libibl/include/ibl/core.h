// ibl::core: image-based lighting without files. Umbrella header of the
// core library (GLM and TBB only; ibl.h adds ibl::io's files and colour).
//
// Common principles (apply to every function in libibl; each function then
// documents only its own units and failure modes):
//  * Conventions: ../shared/CONVENTIONS.md, version "ibl-conventions-v1".
//    Right-handed, +Y up, forward +Z, right -X. A direction points from the
//    probe centre towards the environment. Pixel (i, j) has its centre at
//    ((i + 0.5) / W, (j + 0.5) / H); v grows downwards.
//  * Units: pixel values are linear scene-referred radiance; solid angles in
//    steradians; angles in the public API are radians unless a name ends in
//    "Deg".
//  * Numerics: every reduction over texels accumulates in double.
//  * Threading: heavy calls take an ExecOptions (thread count, progress
//    callback); they use TBB and fall back to a serial loop for small work.
//  * Errors: public entry points validate their inputs and return a
//    Result<T> (a value or an Error with a one-line message). Internal code
//    asserts. Nothing throws across the API except std::bad_alloc.
#pragma once
#include "ibl/compare.h"
#include "ibl/convert.h"
#include "ibl/dfg.h"
#include "ibl/error.h"
#include "ibl/exec.h"
#include "ibl/filter.h"
#include "ibl/image.h"
#include "ibl/integrate.h"
#include "ibl/layout.h"
#include "ibl/memory.h"
#include "ibl/orient.h"
#include "ibl/sampling.h"
#include "ibl/sh.h"
#include "ibl/stats.h"
#include "ibl/synth.h"
#include "ibl/text.h"
#include "ibl/tonemap.h"
