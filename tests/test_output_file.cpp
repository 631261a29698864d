// Output files whole or not at all (core::write_file, core::OutputFile): the bytes, no
// temporary left behind, and failures (missing folder, a write refused for size, an
// interruption) as InputErrors naming the file, with nothing under the final name.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "usvs/core/errors.hpp"
#include "usvs/core/output_file.hpp"

using namespace usvs;
namespace fs = std::filesystem;

namespace {
// A fresh folder per test.
fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("usvs_test_output_file_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
std::size_t entries(const fs::path& d) { return std::size_t(std::distance(fs::directory_iterator(d), fs::directory_iterator())); }
}  // namespace

TEST(OutputFile, WritesTheBytesAndLeavesNoTemporary) {
  const fs::path d = scratch("bytes");
  std::string bytes(100000, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = char(i * 7919 % 251);
  core::write_file((d / "a.bin").string(), bytes);
  EXPECT_EQ(read(d / "a.bin"), bytes);
  core::write_file((d / "b.csv").string(), [](std::ostream& o) { o << "x,y\n" << 1.5 << ',' << 2 << '\n'; });
  EXPECT_EQ(read(d / "b.csv"), "x,y\n1.5,2\n");
  core::write_file((d / "a.bin").string(), "replaced");  // over an existing file
  EXPECT_EQ(read(d / "a.bin"), "replaced");
  EXPECT_EQ(entries(d), 2u);
}

TEST(OutputFile, AMissingFolderIsAnInputErrorNamingTheFile) {
  const fs::path d = scratch("missing");
  const std::string path = (d / "no" / "such" / "x.csv").string();
  try {
    core::write_file(path, "abc");
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file or directory"), std::string::npos) << e.what();
  }
  EXPECT_EQ(entries(d), 0u);
}

// A write that the system refuses part way (the file-size limit, as a full disk would):
// nothing under the final name, no temporary, the reason in the message.
TEST(OutputFile, AFailedWriteLeavesNothing) {
  const fs::path d = scratch("full");
  core::write_file((d / "kept.txt").string(), "old content");
  struct rlimit old {};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);  // EFBIG instead of the signal
  struct rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message;
  try {
    core::write_file((d / "big.bin").string(), std::string(1 << 20, 'x'));
  } catch (const core::InputError& e) {
    message = e.what();
  }
  try {
    core::write_file((d / "kept.txt").string(), std::string(1 << 20, 'y'));  // would replace it
  } catch (const core::InputError&) {
  }
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_NE(message.find("big.bin"), std::string::npos) << message;
  EXPECT_NE(message.find("File too large"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(d / "big.bin"));
  EXPECT_EQ(read(d / "kept.txt"), "old content");  // the old file stays whole
  EXPECT_EQ(entries(d), 1u);
}

TEST(OutputFile, ATemporaryIsRemovedWithoutCommitOrOnInterruption) {
  const fs::path d = scratch("temps");
  const std::string path = (d / "v.nii.gz").string();
  {
    core::OutputFile out(path);
    EXPECT_EQ(fs::path(out.temp_path()).parent_path(), d);
    EXPECT_EQ(out.temp_path().substr(out.temp_path().size() - 9), "-v.nii.gz");  // extensions kept
    std::ofstream(out.temp_path()) << "partial";
    EXPECT_EQ(entries(d), 1u);
  }  // not committed
  EXPECT_EQ(entries(d), 0u);

  core::OutputFile a((d / "a.png").string()), b((d / "b.png").string());
  std::ofstream(a.temp_path()) << "a";
  std::ofstream(b.temp_path()) << "b";
  a.commit();  // finished: kept whole
  core::remove_unfinished_outputs();
  EXPECT_EQ(entries(d), 1u);
  EXPECT_EQ(read(d / "a.png"), "a");
  EXPECT_THROW(b.commit(), core::InputError);
  EXPECT_FALSE(fs::exists(d / "b.png"));

  core::OutputFile c((d / "c.png").string());  // a writer that wrote nothing
  EXPECT_THROW(c.commit(), core::InputError);
  EXPECT_EQ(entries(d), 1u);
}

TEST(OutputFile, ATempFolderIsRemovedWithWhatItHoldsWhenDoneOrOnInterruption) {
  const fs::path d = scratch("folders");
  const std::string path = (d / "v.mhd").string();
  {
    const core::TempFolder tmp(path);
    EXPECT_EQ(fs::path(tmp.path()).parent_path(), d);
    std::ofstream(fs::path(tmp.path()) / "v.raw") << "partial";
    EXPECT_EQ(entries(d), 1u);
  }
  EXPECT_EQ(entries(d), 0u);

  const core::TempFolder tmp(path);  // a .mhd write interrupted: the folder goes, its files too
  std::ofstream(fs::path(tmp.path()) / "v.raw") << "partial";
  std::ofstream(fs::path(tmp.path()) / "v.mhd") << "partial";
  core::remove_unfinished_outputs();
  EXPECT_EQ(entries(d), 0u);
}
