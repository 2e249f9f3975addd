#pragma once
// A periodic solid repeated r x r x r times: the same particles and bonds in
// every copy, a bond across a face of the box joined to the neighbouring
// copy's partner. A larger workload of the same structure in a fraction of
// the time building it would take (the benchmarks at sizes nearer the
// paper's, the cost probe of `grainpress plan`). Ids 1..r^3 n, copy-major.

namespace gp {

struct System;

System replicated(const System& one, int r);

}  // namespace gp
