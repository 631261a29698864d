#include "usvs/core/output_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <set>
#include <sstream>

#include "usvs/core/errors.hpp"

namespace usvs::core {

namespace {
std::mutex registry_mutex;
std::set<std::string>& registry() {  // temporaries not yet committed
  static std::set<std::string> r;
  return r;
}

[[noreturn]] void fail(const std::string& path, const std::string& why) {
  throw InputError("cannot write '" + path + "': " + why);
}

std::string temp_name(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(path);
  const std::string name = ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" + p.filename().string();
  return (p.parent_path() / name).string();
}
}  // namespace

OutputFile::OutputFile(std::string path) : path_(std::move(path)), temp_(temp_name(path_)) {
  if (std::filesystem::path(path_).filename().empty()) fail(path_, "not a file name");
  const std::lock_guard<std::mutex> lock(registry_mutex);
  registry().insert(temp_);
}

OutputFile::~OutputFile() {
  if (committed_) return;
  const std::lock_guard<std::mutex> lock(registry_mutex);
  ::unlink(temp_.c_str());
  registry().erase(temp_);
}

void OutputFile::commit() {
  const int fd = ::open(temp_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(path_, std::string("the writer left no file (") + std::strerror(errno) + ")");
  const bool synced = ::fsync(fd) == 0;
  const int sync_errno = errno;
  ::close(fd);
  if (!synced) fail(path_, std::strerror(sync_errno));
  const std::lock_guard<std::mutex> lock(registry_mutex);
  if (!registry().count(temp_)) fail(path_, "interrupted");  // removed by remove_unfinished_outputs
  if (std::rename(temp_.c_str(), path_.c_str()) != 0) fail(path_, std::strerror(errno));
  registry().erase(temp_);
  committed_ = true;
}

void write_file(const std::string& path, std::string_view bytes) {
  OutputFile out(path);
  const int fd = ::open(out.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) fail(path, std::strerror(errno));
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = n < 0 ? errno : EIO;
      ::close(fd);
      fail(path, std::strerror(e));
    }
    done += std::size_t(n);
  }
  if (::close(fd) != 0) fail(path, std::strerror(errno));
  out.commit();
}

void write_file(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::ostringstream s;
  write(s);
  write_file(path, s.view());
}

TempFolder::TempFolder(const std::string& path) : dir_(temp_name(path)) {
  std::error_code ec;
  if (!std::filesystem::create_directory(dir_, ec)) fail(path, ec ? ec.message() : "a temporary folder exists");
  const std::lock_guard<std::mutex> lock(registry_mutex);
  registry().insert(dir_);
}

TempFolder::~TempFolder() {
  const std::lock_guard<std::mutex> lock(registry_mutex);
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
  registry().erase(dir_);
}

void create_output_folder(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) fail(dir, ec.message());
}

void remove_unfinished_outputs() noexcept {
  const std::lock_guard<std::mutex> lock(registry_mutex);
  std::error_code ec;
  for (const std::string& t : registry()) std::filesystem::remove_all(t, ec);  // a file or a TempFolder
  registry().clear();
}

}  // namespace usvs::core
