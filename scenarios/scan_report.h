#pragma once
/// @file Harness-side records of a scan (issue 5): scan.json text and the height-map picture with
/// the true skin features outlined. Shared by `preflight scan`, the closed-loop runner and the
/// demo. These read ground truth: never give their outputs to an inspector.

#include <string>
#include <vector>

#include "render/ray/aircraft_scan.h"
#include "scenarios/case_record.h"
#include "scenarios/cloud_picture.h"
#include "scenarios/scan_world.h"

namespace preflight {

/// scan.json: format "preflight-scan/1", version, input path, case hash, source hash, case
/// seed, the target, the station, the rig's aim (joint state, reachability, incidence), the
/// scanner-frame pose error, the feature keys (id → scenario key) and the scan metadata
/// (ScanMetadataJson: X_AS true/believed, scanner, sweep, patch, defects). Deterministic
/// (2-space indent, trailing newline).
std::string ScanRecordJson(const CaseRecord& record, const ScanPlan& plan, const ScanResult& scan,
                           const std::string& input);

/// Outlines (in S of the scan's true pose) of the true skin features that have points in the
/// cloud: ellipses for dents/protrusions/holes (green/orange/grey), the polyline of a scratch
/// (cyan), a box around a rivet row or a repair patch (dashed yellow), labelled "#id type".
std::vector<CloudPictureMark> TruthMarks(const ScanPlan& plan, const ScanResult& scan);

/// PNG bytes: CloudHeightMapPng of the cloud with TruthMarks and `extra` marks on top.
std::string ScanHeightMapPng(const ScanPlan& plan, const ScanResult& scan, const std::string& title,
                             const std::vector<CloudPictureMark>& extra = {});

}  // namespace preflight
