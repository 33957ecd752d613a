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

// Dial's bucket queue: a ring of R >= max_w + 1 buckets (R a power of two, at
// least 64), so every pending distance d in [cur, cur + max_w] has its own
// bucket d & (R - 1). A bitmap of non-empty buckets lets the search jump over
// empty ones (fine quanta leave most buckets empty). Lazy deletion: callers skip
// entries whose distance is stale.
struct DialQueue {
    std::vector<std::vector<std::int32_t>> ring;
    std::vector<std::uint64_t> nonempty;  // one bit per bucket
    std::uint32_t mask = 0;

    void reset(std::int32_t max_w) {
        std::size_t size = 64;
        while (size < static_cast<std::size_t>(max_w) + 1) size *= 2;
        if (ring.size() != size) {
            ring.assign(size, {});
            nonempty.assign(size / 64, 0);
            mask = static_cast<std::uint32_t>(size - 1);
        }
        for (std::size_t w = 0; w < nonempty.size(); ++w) {
            for (std::uint64_t bits = nonempty[w]; bits; bits &= bits - 1) ring[w * 64 + __builtin_ctzll(bits)].clear();
            nonempty[w] = 0;
        }
    }
    void push(std::int32_t v, std::int32_t d) {
        const std::uint32_t slot = static_cast<std::uint32_t>(d) & mask;
        ring[slot].push_back(v);
        nonempty[slot >> 6] |= std::uint64_t{1} << (slot & 63);
    }
    std::vector<std::int32_t>& bucket(std::int32_t d) { return ring[static_cast<std::uint32_t>(d) & mask]; }
    void clear(std::int32_t d) {
        const std::uint32_t slot = static_cast<std::uint32_t>(d) & mask;
        ring[slot].clear();
        nonempty[slot >> 6] &= ~(std::uint64_t{1} << (slot & 63));
    }
    // Smallest pending distance >= cur, or -1 when the queue is empty.
    std::int32_t next(std::int32_t cur) const {
        const std::uint32_t slot = static_cast<std::uint32_t>(cur) & mask;
        const std::size_t words = nonempty.size();
        const std::size_t w0 = slot >> 6;
        std::uint64_t bits = nonempty[w0] & (~std::uint64_t{0} << (slot & 63));
        if (bits) return cur + static_cast<std::int32_t>(w0 * 64 + __builtin_ctzll(bits) - slot);
        for (std::size_t k = 1; k <= words; ++k) {
            const std::size_t w = (w0 + k) % words;
            bits = nonempty[w];
            if (k == words) bits &= (std::uint64_t{1} << (slot & 63)) - 1;  // back in the first word
            if (bits) {
                const std::size_t pos = w * 64 + __builtin_ctzll(bits);
                return cur + static_cast<std::int32_t>((pos + ring.size() - slot) & mask);
            }
        }
        return -1;
    }
};

}  // namespace warehouse::detail
