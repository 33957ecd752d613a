// shortest_paths: every path is a valid edge sequence from start to goal whose
// length equals the Floyd-Warshall distance; masks are respected; ties are
// deterministic (same answer with 1 and 2 threads, and query order invariant).
#include <cmath>
#include <limits>

#include "check.hpp"

using check::Graph;

static double edge_len(const Graph& g, std::int32_t a, std::int32_t b) {
    double best = std::numeric_limits<double>::infinity();
    for (int e = g.indptr[a]; e < g.indptr[a + 1]; ++e)
        if (g.indices[e] == b) best = std::min(best, g.lengths[e]);
    return best;
}

// Length of the path or -1 when it is not a walk along edges from s to t.
static double walk_length(const Graph& g, const std::int32_t* p, std::int64_t len, std::int32_t s, std::int32_t t) {
    if (len == 0 || p[0] != s || p[len - 1] != t) return -1;
    double total = 0;
    for (std::int64_t i = 0; i + 1 < len; ++i) {
        const double l = edge_len(g, p[i], p[i + 1]);
        if (std::isinf(l)) return -1;
        total += l;
    }
    return total;
}

// Reference with a mask: Floyd-Warshall on the graph where disallowed nodes
// keep only their out-edges (may be a start) and in-edges (may be a goal) but
// are never passed through: d(s, t) = min over allowed intermediates.
static double masked_reference(const Graph& g, const std::vector<std::uint8_t>& allowed, int s, int t) {
    const int n = g.n();
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> dist(n, inf);
    std::vector<char> done(n, 0);
    dist[s] = 0;
    for (;;) {
        int v = -1;
        for (int u = 0; u < n; ++u)
            if (!done[u] && dist[u] < inf && (v < 0 || dist[u] < dist[v])) v = u;
        if (v < 0) break;
        done[v] = 1;
        if (v == t) break;
        if (v != s && !allowed[v]) continue;
        for (int e = g.indptr[v]; e < g.indptr[v + 1]; ++e)
            dist[g.indices[e]] = std::min(dist[g.indices[e]], dist[v] + g.lengths[e]);
    }
    return dist[t];
}

int main() {
    std::mt19937 rng(777);
    for (int trial = 0; trial < 60; ++trial) {
        const int rows = 2 + trial % 6, cols = 3 + (trial * 5) % 8;
        Graph g = check::random_grid(rng, rows, cols, 0.2, 0.85, static_cast<check::Lengths>(trial % 4));
        const int n = g.n();
        const auto ref = check::floyd_warshall(g);
        std::uniform_int_distribution<int> node(0, n - 1);
        const int count = 200;
        std::vector<std::int32_t> s(count), t(count);
        for (int i = 0; i < count; ++i) s[i] = node(rng), t[i] = node(rng) % std::max(1, n / 3);  // shared goals
        const auto batch = warehouse::shortest_paths(g.view(), s.data(), t.data(), count, nullptr, 1);
        CHECK(static_cast<int>(batch.offsets.size()) == count + 1);
        bool ok = true;
        for (int i = 0; i < count; ++i) {
            const auto len = batch.offsets[i + 1] - batch.offsets[i];
            const double d = ref[s[i] * n + t[i]];
            if (std::isinf(d)) {
                ok = ok && len == 0;
            } else {
                const double w = walk_length(g, batch.nodes.data() + batch.offsets[i], len, s[i], t[i]);
                ok = ok && w >= 0 && check::close(w, d);
            }
        }
        CHECK(ok);
        // Threads and query order do not change any path.
        const auto again = warehouse::shortest_paths(g.view(), s.data(), t.data(), count, nullptr, 2);
        CHECK(again.nodes == batch.nodes && again.offsets == batch.offsets);
        const auto single = warehouse::shortest_paths(g.view(), s.data() + 7, t.data() + 7, 1, nullptr, 1);
        CHECK(std::vector<std::int32_t>(batch.nodes.begin() + batch.offsets[7], batch.nodes.begin() + batch.offsets[8]) ==
              single.nodes);

        // Masks: random allowed sets; paths avoid disallowed interior nodes and are optimal under the mask.
        std::vector<std::uint8_t> allowed(n);
        for (auto& a : allowed) a = std::uniform_real_distribution<double>(0, 1)(rng) < 0.7;
        const auto masked = warehouse::shortest_paths(g.view(), s.data(), t.data(), count, allowed.data(), 1);
        bool mok = true;
        for (int i = 0; i < count; ++i) {
            const auto b = masked.offsets[i], len = masked.offsets[i + 1] - b;
            const double d = masked_reference(g, allowed, s[i], t[i]);
            if (std::isinf(d)) {
                mok = mok && len == 0;
                continue;
            }
            const double w = walk_length(g, masked.nodes.data() + b, len, s[i], t[i]);
            mok = mok && w >= 0 && check::close(w, d);
            for (std::int64_t k = 1; k + 1 < len; ++k) mok = mok && allowed[masked.nodes[b + k]];
        }
        CHECK(mok);
    }

    // Tie-breaking: a 2x2 square 0-1 / 2-3, two shortest routes 0->3; CSR order
    // of node 0's edges decides (first out-edge on a shortest path).
    {
        Graph g;
        g.indptr = {0, 2, 3, 4, 4};
        g.indices = {2, 1, 3, 3};  // 0 -> 2 listed first
        g.lengths = {1, 1, 1, 1};
        std::int32_t s = 0, t = 3;
        const auto b = warehouse::shortest_paths(g.view(), &s, &t, 1, nullptr, 0);
        CHECK((b.nodes == std::vector<std::int32_t>{0, 2, 3}));
        g.lengths = {1.5, 1.5, 1.5, 1.5};  // unit lengths, another unit
        CHECK((warehouse::shortest_paths(g.view(), &s, &t, 1, nullptr, 0).nodes == std::vector<std::int32_t>{0, 2, 3}));
        g.lengths = {1.0, 1.0, 2.0, 2.0};  // Dial branch, still tied
        CHECK((warehouse::shortest_paths(g.view(), &s, &t, 1, nullptr, 0).nodes == std::vector<std::int32_t>{0, 2, 3}));
        g.lengths = {1.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0};  // heap branch (no quantum), still tied
        CHECK((warehouse::shortest_paths(g.view(), &s, &t, 1, nullptr, 0).nodes == std::vector<std::int32_t>{0, 2, 3}));
    }

    // Zero-length cycle does not trap the descent: 0 <-> 1 (length 0), 1 -> 2 (length 1), plus 0 -> 2 (length 5).
    {
        Graph g;
        g.indptr = {0, 2, 4, 4};
        g.indices = {1, 2, 0, 2};
        g.lengths = {0.0, 5.0, 0.0, 1.0};
        std::int32_t s = 0, t = 2;
        const auto b = warehouse::shortest_paths(g.view(), &s, &t, 1, nullptr, 0);  // Dial
        CHECK((b.nodes == std::vector<std::int32_t>{0, 1, 2}));
        g.lengths = {0.0, 5.0 / 3.0, 0.0, 1.0 / 3.0};  // heap
        CHECK((warehouse::shortest_paths(g.view(), &s, &t, 1, nullptr, 0).nodes == std::vector<std::int32_t>{0, 1, 2}));
    }

    // Start == goal, disallowed start and goal, unreachable goal.
    {
        Graph g;
        g.indptr = {0, 1, 2, 2, 2};
        g.indices = {1, 2};
        g.lengths = {1, 1};
        std::vector<std::uint8_t> allowed{0, 1, 0, 1};
        std::vector<std::int32_t> s{0, 2, 0, 3}, t{2, 2, 3, 0};
        const auto b = warehouse::shortest_paths(g.view(), s.data(), t.data(), 4, allowed.data(), 0);
        CHECK((b.offsets == std::vector<std::int64_t>{0, 3, 4, 4, 4}));
        CHECK((b.nodes == std::vector<std::int32_t>{0, 1, 2, 2}));
        allowed[1] = 0;  // the only interior node is now closed
        const auto c = warehouse::shortest_paths(g.view(), s.data(), t.data(), 1, allowed.data(), 0);
        CHECK(c.offsets[1] == 0);
    }
    return check::report("test_shortest_paths");
}
