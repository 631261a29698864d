// Force-included before ITK's headers when clang compiles src/io/volume_itk.cpp (the fuzz
// tree, scripts/fuzz.sh). Debian's ITK 5.2 was configured with GCC, so its generated
// itk_compiler_detection.h knows GCC only and stops with "Unsupported compiler" under clang.
// Clang implements every C++17 feature that header tests for, so it is read once here as if
// by GCC 12 (the Debian 12 compiler); the compiler's own macros are restored right after.
#pragma push_macro("__clang__")
#pragma push_macro("__GNUC__")
#pragma push_macro("__GNUC_MINOR__")
#undef __clang__
#undef __GNUC__
#undef __GNUC_MINOR__
#define __GNUC__ 12
#define __GNUC_MINOR__ 2
#include <itk_compiler_detection.h>
#pragma pop_macro("__GNUC_MINOR__")
#pragma pop_macro("__GNUC__")
#pragma pop_macro("__clang__")
