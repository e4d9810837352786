// PLACEHOLDER — being written (fuselage + skin items). Replaced by the full generator.
#include "assets/a320_internal.h"
namespace preflight::a320 {
void BuildFuselage(BuildContext& ctx) {}
}  // namespace preflight::a320
