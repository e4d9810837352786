// PLACEHOLDER — being written (engines).
#include "assets/a320_internal.h"
namespace preflight::a320 {
void BuildEngines(BuildContext& ctx) {}
}  // namespace preflight::a320
