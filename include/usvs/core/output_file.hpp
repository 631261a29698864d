#pragma once
/// Output files written whole or not at all (docs/cli.md "Output files and interruptions"):
/// the bytes go to a temporary file beside the final one (same folder, so that the rename is
/// atomic), which is flushed to disk, checked and renamed over the final name. A failure (a
/// folder that cannot be written, a full disk) removes the temporary and is an InputError
/// naming the file and the system's reason; so is an interruption, through
/// remove_unfinished_outputs().
#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>

namespace usvs::core {

/// Writes `bytes` to `path`, whole or not at all.
void write_file(const std::string& path, std::string_view bytes);
/// The same for what `write` puts into a stream (written to memory first, then as above).
void write_file(const std::string& path, const std::function<void(std::ostream&)>& write);

/// For writers that take a file name (a library's writer): `temp_path()` is the file to
/// write, named ".tmp-PID-N-NAME" beside `path` (NAME's extensions kept, for writers that pick
/// the format by extension); commit() checks it was written and renames it over `path`.
/// Destroyed without commit(), the temporary is removed.
class OutputFile {
 public:
  explicit OutputFile(std::string path);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const std::string& temp_path() const { return temp_; }
  /// Flushes the temporary to disk and renames it; InputError (temporary removed) on failure.
  void commit();

 private:
  std::string path_, temp_;
  bool committed_ = false;
};

/// For writers that write several files under their own names (a .mhd and its .raw): a fresh,
/// empty folder ".tmp-PID-N-NAME" beside `path`, removed with what it holds when destroyed or
/// by remove_unfinished_outputs(). Move the finished files out of it, the one that names the
/// others last.
class TempFolder {
 public:
  explicit TempFolder(const std::string& path);
  ~TempFolder();
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  [[nodiscard]] const std::string& path() const { return dir_; }

 private:
  std::string dir_;
};

/// Creates the folder `dir` and its parents where missing; InputError "cannot write 'DIR': REASON".
void create_output_folder(const std::string& dir);

/// Removes the temporaries of every OutputFile not yet committed and every TempFolder, in any thread (for the
/// command line's interrupt handling; not async-signal-safe: call it from a normal thread).
void remove_unfinished_outputs() noexcept;

}  // namespace usvs::core
