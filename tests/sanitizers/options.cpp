// Default options of the sanitizers, linked into every executable of a USVS_SANITIZE build
// (cmake/sanitize.cmake), so that ctest, the shell tests and a direct run all use them;
// ASAN_OPTIONS, UBSAN_OPTIONS and LSAN_OPTIONS in the environment still override them.
// Suppressions apply to third-party code only; each file says why for each entry.
extern "C" {
const char* __asan_default_options() { return "detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"; }
const char* __ubsan_default_options() {
  return "halt_on_error=1:print_stacktrace=1:suppressions=" USVS_SANITIZER_DIR "/ubsan.supp";
}
const char* __lsan_default_options() { return "suppressions=" USVS_SANITIZER_DIR "/lsan.supp"; }
}
