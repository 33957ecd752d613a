// Internal: shortcut for distance matrices on aisle-like graphs.
//
// Warehouse graphs are mostly chains: aisle cells with exactly two neighbours.
// A shortest path from a source s on a chain either stays on the chain (it then
// walks straight along it, since chain nodes have two neighbours) or leaves it
// through the first junction met in one of the two directions. So
//   d(s, t) = min( along-chain walk s -> t,  min over exits (J, c) of c + d(J, t) )
// and one search per *junction* used as an exit replaces one search per source.
// Junction = any node whose undirected neighbourhood (in- and out-neighbours)
// is not exactly two distinct other nodes. One-way chains simply have an exit in
// one direction only.
#pragma once

#include <cstdint>
#include <vector>

#include "warehouse/routing.hpp"

namespace warehouse::detail {

struct ChainPlan {
    bool use = false;                       // worth it (few exits compared with sources)
    std::vector<std::int32_t> junctions;    // distinct exit junctions to search from
    // Per source i: exits exit_junction[k] (index into junctions) at exit_cost[k]
    // for k in exit_begin[i] .. exit_begin[i+1]; same for direct along-chain hits
    // (direct_node[k] at direct_cost[k]), the source itself included at cost 0.
    std::vector<std::int64_t> exit_begin, direct_begin;
    std::vector<std::int32_t> exit_junction, direct_node;
    std::vector<double> exit_cost, direct_cost;
};

// Decides and plans; returns use = false when most sources are junctions
// themselves (grids, open floors) and plain per-source searches are as good.
ChainPlan plan_chains(const CsrGraph& g, const std::int32_t* sources, std::int64_t n_sources);

}  // namespace warehouse::detail
