# Runtime options of the sanitizer build (VSGRASP_SANITIZE=ON), sourced by
# scripts/test.sh before its ctest; source it yourself to run a test of
# build-asan/ by hand:  . scripts/sanitizers/env.sh
#   ASan: stop at the first report (halt_on_error), LeakSanitizer on at exit
#     (detect_leaks), globals' initialisation order checked.
#   UBSan: a stack trace with each report; the build already makes every
#     report fatal (-fno-sanitize-recover=undefined).
#   LSan: the suppressions in lsan.supp, each justified there.
#   Mesa's llvmpipe renders on this thread (LP_NUM_THREADS=0): its worker threads,
#   torn down as the EGL display goes at exit, are where LeakSanitizer's tracer
#   crashed once ("Tracer caught signal 11", `sim snapshot` of the D4xx scene,
#   2026-12-24); the images are the same with any thread count.
_vsgrasp_san_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:check_initialization_order=1:strict_init_order=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$_vsgrasp_san_dir/lsan.supp:print_suppressions=0"
export LP_NUM_THREADS=0
unset _vsgrasp_san_dir
