#pragma once
// Recovers pinhole intrinsics from an organised XYZ grid: least squares of
// u = fx * x/z + cx and v = fy * y/z + cy over all valid points.
#include "vsgrasp/clouds/intrinsics_fit.h"  // IntrinsicsEstimate; the same fit without PCL types
#include "vsgrasp/clouds/organized_cloud.h"

namespace vsgrasp {

// Throws vsgrasp::Error naming `what` if the cloud is not organised or has too
// few valid points spread over rows and columns to fit (fewer than 100, or
// all in one row/column).
IntrinsicsEstimate estimateIntrinsics(const Cloud& cloud, const std::string& what = "cloud");

}  // namespace vsgrasp
