// The pending entries of a pixel's ray state (shaders/shared/direct.h DirectPixelState: slot 0
// in entry/entryXiS, slot 1 in entry2/entry2XiS), shared by the per-pixel consumers
// (shaders/direct.comp, shaders/proxy.comp) and the segment work list (segment_collect.comp
// and the list kernels). An entry takes the slot of a pending entry of its element, else a free
// one, else slot 1 (the callers' rule decides whether it replaces what waits there); an exit
// completes the segment of its element's slot, if any. Slot 0's entry.y (terminated) stays.
#ifndef XIRAY_PENDING_ENTRY_GLSL
#define XIRAY_PENDING_ENTRY_GLSL

uint entrySlot(uvec4 entry0, uvec4 entry1, uint e) {
  if (entry0.x == e + 1u) return 0u;
  if (entry1.x == e + 1u) return 1u;
  return entry0.x == 0u ? 0u : 1u;
}

// Whether an entry of element e meets an entry of e that waits while the other slot is free.
// Then both wait, the older in slot 0 (so that exitSlot, which prefers slot 0, closes the
// older first): where the inflated hull folds over a concave surface the peel can deliver an
// element's re-entry before its exit (the ray leaves the element and comes back through the
// same face), and replacing the waiting entry would lose both segments.
bool secondEntryWaits(uvec4 entry0, uvec4 entry1, uint e) {
  return (entry0.x == e + 1u && entry1.x == 0u) || (entry1.x == e + 1u && entry0.x == 0u);
}

// -1 where no entry of element e waits.
int exitSlot(uvec4 entry0, uvec4 entry1, uint e) {
  return entry0.x == e + 1u ? 0 : (entry1.x == e + 1u ? 1 : -1);
}

uvec4 slotEntry(DirectPixelState s, uint slot) { return slot == 0u ? s.entry : s.entry2; }
vec4 slotXiS(DirectPixelState s, uint slot) { return slot == 0u ? s.entryXiS : s.entry2XiS; }

void setSlot(inout DirectPixelState s, uint slot, uvec4 entry, vec4 xiS) {
  if (slot == 0u) {
    s.entry = uvec4(entry.x, s.entry.y, entry.z, entry.w);
    s.entryXiS = xiS;
  } else {
    s.entry2 = entry;
    s.entry2XiS = xiS;
  }
}

// Keeps element e's waiting entry in slot 0 and the new one (entry, xiS) in slot 1
// (secondEntryWaits).
void addSecondEntry(inout DirectPixelState s, uvec4 entry, vec4 xiS) {
  if (s.entry.x == 0u) {
    s.entry = uvec4(s.entry2.x, s.entry.y, s.entry2.z, s.entry2.w);
    s.entryXiS = s.entry2XiS;
  }
  s.entry2 = entry;
  s.entry2XiS = xiS;
}

void clearSlot(inout DirectPixelState s, uint slot) {
  if (slot == 0u)
    s.entry.x = 0u;
  else
    s.entry2.x = 0u;
}

#endif
