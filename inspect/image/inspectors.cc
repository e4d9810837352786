// The registry of walk-around image inspectors (item_inspector.h). One line per item type.

#include "inspect/image/item_inspector.h"

namespace preflight {

std::unique_ptr<ItemInspector> MakeImageInspector(ItemType type) {
  switch (type) {
    case ItemType::kOxygenBay: return MakeOxygenBayInspector();
    case ItemType::kStaticPort: return MakeStaticPortInspector();
    case ItemType::kEngine: return MakeEngineInspector();
    default: return nullptr;  // §3.6.2–3.7: added by the next issues on this frame
  }
}

bool HasImageInspector(ItemType type) { return MakeImageInspector(type) != nullptr; }

std::vector<Verdict> ItemInspector::Decide(const ItemContext& ctx, const std::vector<ViewAnalysis>& analyses) const {
  std::vector<Verdict> out;
  for (Verification v : ctx.item->verifications) {
    Verdict best;
    best.item_id = ctx.item->id;
    best.type = v;
    best.outcome = Outcome::kNotFound;
    best.reason = "not detected on any image";
    for (const ViewAnalysis& a : analyses)
      for (const Verdict& e : a.evidence)
        if (e.type == v) best = e;
    out.push_back(best);
  }
  return out;
}

}  // namespace preflight
