// Internal: distance matrices on aisle-like graphs through a contracted
// junction graph.
//
// Warehouse graphs are mostly chains: aisle cells with exactly two (undirected)
// neighbours between a few dozen junctions (cross-aisle crossings, dead ends).
// Junction = a node whose undirected neighbourhood is not exactly two distinct
// other nodes, or that has a self-loop (as in chains.hpp); one node of each
// junction-free cycle is promoted to a junction. Every chain then runs between
// two junction ends A and B (A == B for loops), and a path that leaves a chain
// node does so straight to A or B. So, with D the junction-to-junction
// distances (Floyd-Warshall on the contracted graph: one edge per chain
// direction and per junction-junction edge),
//   X(J, t)    = min( D(J, A_t) + walk(A_t -> t),  D(J, B_t) + walk(B_t -> t) )
//   d(s, t)    = min( walk(s -> A_s) + X(A_s, t),  walk(s -> B_s) + X(B_s, t),
//                     walk along the chain s -> t  (same chain only) )
// with junctions as their own chain ends at cost 0. Walks come from prefix
// sums along each chain. Cost: O(n + m + J^3 + J * targets + sources * targets),
// no search over the full graph at all.
//
// Exactness: with equal lengths (BFS) or lengths on a common quantum (Dial),
// all of this runs on integer-valued doubles (hop counts, integer lengths) and
// is scaled once at the end, so results are bit-identical to the plain
// searches; with arbitrary lengths (heap Dijkstra) sums are taken in another
// order and may differ in the last bits.
#pragma once

#include <cstdint>

#include "lengths.hpp"
#include "warehouse/routing.hpp"

namespace warehouse::detail {

// Fills the row-major [n_sources, n_targets] buffer `out` and returns true, or
// returns false (out untouched) when the graph is not chain-like enough for it
// to pay: fewer than 32 sources, more than half as many junctions as sources,
// or a Floyd-Warshall that would cost more than the plain searches.
// Ids must already be validated.
bool junction_matrix(const CsrGraph& g, const LengthModel& lm, const std::int32_t* sources, std::int64_t n_sources,
                     const std::int32_t* targets, std::int64_t n_targets, int threads, double* out);

}  // namespace warehouse::detail
