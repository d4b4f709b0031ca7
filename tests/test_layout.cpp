#include <gtest/gtest.h>
#include "ibl/layout.h"
TEST(Layout, Placeholder) { EXPECT_STREQ(ibl::layoutName(ibl::Layout::latlong), "latlong"); }
