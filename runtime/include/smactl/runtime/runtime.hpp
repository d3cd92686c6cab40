// smactl::runtime: the lightweight executor (schedule player, PI, safety, DAQ backends, logger).
// It must never depend on Ipopt, Ceres or NLopt. Nothing is implemented yet: this header fixes
// the namespace and the target that later work fills.
#pragma once
namespace smactl::runtime {}
