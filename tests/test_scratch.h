// A test fixture with a fresh folder per test under the build tree
// (IBL_TEST_TMP/<group>/<suite>.<test>). No temporary ".name.tmp.XXXXXX"
// file of the writers may survive a test; the folder is removed when the
// test passed and kept for inspection when it failed.
#pragma once
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace ibl::test {

class ScratchDirTest : public ::testing::Test {
protected:
    explicit ScratchDirTest(std::string group) : group_(std::move(group)) {}
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = std::filesystem::path(IBL_TEST_TMP) / group_ /
               (std::string(info->test_suite_name()) + "." + info->name());
        std::filesystem::remove_all(dir_);
        std::filesystem::create_directories(dir_);
    }
    void TearDown() override {
        for (const auto& e : std::filesystem::recursive_directory_iterator(dir_))
            EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
        if (!HasFailure()) std::filesystem::remove_all(dir_);
    }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::filesystem::path dir_;

private:
    std::string group_;
};

}  // namespace ibl::test
