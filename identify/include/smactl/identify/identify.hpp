// smactl::identify: Ceres problems that fit material and thermal parameters to tensile logs,
// wire transients and beam transients (DESIGN.md, identify/). Nothing is implemented yet: this
// header fixes the namespace and the target that later work fills.
#pragma once
namespace smactl::identify {}
