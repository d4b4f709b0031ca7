// ibl: image-based lighting toolkit. Umbrella header: ibl::core (core.h,
// where the principles every function follows are written) and ibl::io
// (io.h: files and colour).
#pragma once
#include "ibl/core.h"
#include "ibl/io.h"
