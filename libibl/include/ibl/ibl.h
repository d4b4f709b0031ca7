// ibl: image-based lighting toolkit. Umbrella header.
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
#include "ibl/error.h"
#include "ibl/image.h"
#include "ibl/layout.h"
#include "ibl/orient.h"
#include "ibl/convert.h"
#include "ibl/io.h"
#include "ibl/stats.h"
#include "ibl/synth.h"
