// Internal: how a graph's edge lengths let us search it.
//
// - all lengths equal                    -> breadth-first search (hops * length);
// - all lengths integer multiples of a    -> Dial's bucket queue on integer lengths
//   common quantum (dyadic 2^-p or         (O(1) per queue operation instead of a
//   decimal 10^-d), small enough           binary heap's O(log n));
// - anything else                        -> binary-heap Dijkstra on doubles.
//
// With a quantum, distances are computed exactly in integers and reported as
// integer * quantum. For dyadic quanta that is bit-identical to summing the
// doubles; for decimal ones it is the correctly rounded exact sum (it can differ
// from naive double summation in the last ulp).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "warehouse/routing.hpp"

namespace warehouse::detail {

enum class SearchKind { Bfs, Dial, Heap };

struct LengthModel {
    SearchKind kind = SearchKind::Bfs;
    double unit = 1.0;              // Bfs: the common length; Dial: the quantum
    std::vector<std::int32_t> w;    // Dial: integer lengths, same slots as the CSR
    std::int32_t max_w = 0;         // Dial: largest integer length
};

// Largest integer length Dial's buckets accept; beyond that the bucket ring is
// mostly empty and the heap wins.
constexpr std::int32_t kMaxDialWeight = 4096;

inline bool try_quantum(const CsrGraph& g, double q, LengthModel& out) {
    std::vector<std::int32_t> w(g.m);
    std::int32_t max_w = 0;
    for (std::int64_t e = 0; e < g.m; ++e) {
        const double x = g.lengths[e] / q;
        const double r = std::nearbyint(x);
        if (r > kMaxDialWeight || std::abs(x - r) > 1e-9 * std::max(1.0, r)) return false;
        w[e] = static_cast<std::int32_t>(r);
        if (w[e] > max_w) max_w = w[e];
    }
    // Integer distances must fit int32: a simple path has at most n - 1 edges.
    if (static_cast<double>(max_w) * static_cast<double>(g.n) >= 2147483647.0) return false;
    out.kind = SearchKind::Dial;
    out.unit = q;
    out.w = std::move(w);
    out.max_w = max_w;
    return true;
}

inline LengthModel length_model(const CsrGraph& g) {
    LengthModel model;
    bool equal = true;
    for (std::int64_t e = 1; e < g.m && equal; ++e) equal = g.lengths[e] == g.lengths[0];
    if (equal) {
        model.kind = SearchKind::Bfs;
        model.unit = g.m > 0 ? g.lengths[0] : 1.0;
        return model;
    }
    for (int p = 0; p <= 12; ++p)
        if (try_quantum(g, std::ldexp(1.0, -p), model)) return model;
    for (int d = 1; d <= 4; ++d)
        if (try_quantum(g, std::pow(10.0, -d), model)) return model;
    model.kind = SearchKind::Heap;
    return model;
}

// Dial's algorithm over a ring of max_w + 1 buckets. Calls relax(v, d, push)
// for each settled node v at integer distance d; relax calls push(u, du) for
// candidate improvements. Lazy deletion: stale entries are skipped by the
// caller-provided `current(v, d)` test.
struct DialQueue {
    std::vector<std::vector<std::int32_t>> ring;
    std::int64_t size = 0;
    void reset(std::int32_t max_w) {
        if (static_cast<std::int32_t>(ring.size()) != max_w + 1) ring.assign(max_w + 1, {});
        for (auto& b : ring) b.clear();
        size = 0;
    }
    void push(std::int32_t v, std::int32_t d) {
        ring[d % ring.size()].push_back(v);
        ++size;
    }
};

}  // namespace warehouse::detail
