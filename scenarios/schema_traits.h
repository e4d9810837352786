#pragma once
/// @file Internal (scenarios/*.cc only): type traits used by the visitors generated from the
/// sections' Fields() lists (scenario.h).

#include <optional>
#include <type_traits>
#include <vector>

#include "scenarios/scenario.h"

namespace preflight::schema {

// Fields<F, O...> cannot be named without arguments, so detect the section types explicitly.
template <class T>
struct IsSection : std::false_type {};
#define PREFLIGHT_SECTION(T)                    \
  template <bool S>                             \
  struct IsSection<T<S>> : std::true_type {};
PREFLIGHT_SECTION(AircraftPriorT)
PREFLIGHT_SECTION(AircraftT)
PREFLIGHT_SECTION(PatchPosT)
PREFLIGHT_SECTION(DentT)
PREFLIGHT_SECTION(ScratchT)
PREFLIGHT_SECTION(HoleT)
PREFLIGHT_SECTION(FastenerRowT)
PREFLIGHT_SECTION(RepairPatchT)
PREFLIGHT_SECTION(SkinT)
PREFLIGHT_SECTION(SpotT)
PREFLIGHT_SECTION(ClutterT)
PREFLIGHT_SECTION(EnvironmentT)
PREFLIGHT_SECTION(PoseT)
PREFLIGHT_SECTION(PoseErrorT)
PREFLIGHT_SECTION(PointingErrorT)
PREFLIGHT_SECTION(RobotT)
PREFLIGHT_SECTION(NoiseT)
PREFLIGHT_SECTION(CameraT)
PREFLIGHT_SECTION(DropoutsT)
PREFLIGHT_SECTION(ScanTargetT)
PREFLIGHT_SECTION(ScannerT)
#undef PREFLIGHT_SECTION
template <>
struct IsSection<Station> : std::true_type {};

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};
template <class T>
struct IsSectionVector : std::false_type {};
template <class T>
struct IsSectionVector<std::vector<T>> : IsSection<T> {};
template <class T>
struct IsOptional : std::false_type {};
template <class T>
struct IsOptional<std::optional<T>> : std::true_type {};


}  // namespace preflight::schema
