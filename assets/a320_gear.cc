// PLACEHOLDER — being written (landing gear, tyres, chocks).
#include "assets/a320_internal.h"
namespace preflight::a320 {
void BuildLandingGear(BuildContext& ctx) {}
}  // namespace preflight::a320
