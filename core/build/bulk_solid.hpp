#pragma once
// The bulk solid of the paper's appendix: a periodic cube of the amorphous
// packing with bonds between all pairs within 1.5 d, r0 = their lengths, and
// the paper's model (Effects::paper()). It is one body, not a grain: every
// particle has grain id 0 ("no grain", as in the measure commands).
#include <cstdint>

#include "core/build/amorphous_packing.hpp"

namespace gp {

System bulk_solid(double side, std::uint64_t seed, BuildReport* report = nullptr);
// With full control over the packing's quench.
System bulk_solid(const AmorphousOptions& o, BuildReport* report = nullptr);

}  // namespace gp
