// PLACEHOLDER — being written (wings + tail).
#include "assets/a320_internal.h"
namespace preflight::a320 {
void BuildWingsAndTail(BuildContext& ctx) {}
}  // namespace preflight::a320
