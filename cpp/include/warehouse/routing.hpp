// Routing core: distance matrices and batched shortest paths on directed CSR
// graphs, and A* on 4-connected grids. Pure C++17 + Eigen; no Python here.
//
// Every entry point validates its inputs and throws std::invalid_argument with a
// message naming the offending argument (pybind11 turns that into ValueError).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace warehouse {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Non-owning view of a directed graph in CSR form: the out-edges of node v are
// indices[indptr[v] .. indptr[v+1]) with lengths[...] (same slots).
struct CsrGraph {
    const std::int32_t* indptr = nullptr;   // [n + 1]
    const std::int32_t* indices = nullptr;  // [m]
    const double* lengths = nullptr;        // [m]
    std::int64_t n = 0;
    std::int64_t m = 0;
};

// indptr[0] == 0, non-decreasing, indptr[n] == m; 0 <= indices < n; lengths
// finite and >= 0. Throws std::invalid_argument otherwise.
void validate_csr(const CsrGraph& g);

// dist[i, j] = shortest distance from sources[i] to targets[j]; +inf when
// unreachable. Breadth-first search when all lengths are equal, Dial's bucket
// queue when they share a small quantum, binary-heap Dijkstra otherwise
// (src/lengths.hpp). threads: 0 = hardware concurrency; the work is split over
// sources only when it is estimated to take more than a few milliseconds, and
// never over more threads than the hardware has. On aisle graphs (mostly
// two-neighbour chains) it searches from the chain junctions instead of from
// every source and combines (src/chains.hpp); results agree to rounding.
RowMatrixXd distance_matrix(const CsrGraph& g, const std::int32_t* sources, std::int64_t n_sources,
                            const std::int32_t* targets, std::int64_t n_targets, int threads = 0);

// A batch of paths in one flat buffer: path i = nodes[offsets[i] .. offsets[i+1]).
struct PathBatch {
    std::vector<std::int32_t> nodes;
    std::vector<std::int64_t> offsets;  // size count + 1
};

// Optimal paths starts[i] -> goals[i], start and goal included, empty when
// unreachable. allowed (may be null) = [n] mask: nodes with 0 are never entered,
// except the goal; the start is always allowed.
//
// One reverse search per distinct goal, then one descent per path. Tie-breaking
// (deterministic): from each node the path takes the FIRST out-edge in CSR order
// whose head may be entered and lies on a shortest path to the goal; with
// Dijkstra "lies on a shortest path" means len + dist(head) == dist(node) exactly
// and the head was settled before the node (which also rules out cycles through
// zero-length edges).
PathBatch shortest_paths(const CsrGraph& g, const std::int32_t* starts, const std::int32_t* goals,
                         std::int64_t count, const std::uint8_t* allowed, int threads = 0);

// 4-connected A* on a rows x cols grid (passable != 0), flat cell ids
// row * cols + col in the result; starts/goals are [count, 2] (row, col).
// See grid_paths.cpp for the exact semantics of each flag combination;
// turn_penalty = false, first_reached = false reproduces TA-RWARE's
// path finder (pyastar2d) move for move.
PathBatch grid_paths(const std::uint8_t* passable, std::int64_t rows, std::int64_t cols,
                     const std::int32_t* starts, const std::int32_t* goals, std::int64_t count,
                     bool turn_penalty = true, bool first_reached = true);

}  // namespace warehouse
