// distance_matrix against Floyd-Warshall on random grids with blocked cells,
// one-way edges and lengths for every search kind (BFS, Dial, heap Dijkstra).
#include <cmath>
#include <limits>

#include "check.hpp"

using check::Graph;

static void compare_all_pairs(const Graph& g, int threads) {
    const int n = g.n();
    std::vector<std::int32_t> all(n);
    for (int v = 0; v < n; ++v) all[v] = v;
    const auto ref = check::floyd_warshall(g);
    const auto d = warehouse::distance_matrix(g.view(), all.data(), n, all.data(), n, threads);
    CHECK(d.rows() == n && d.cols() == n);
    bool ok = true;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) ok = ok && check::close(d(i, j), ref[i * n + j]);
    CHECK(ok);
}

int main() {
    std::mt19937 rng(12345);
    for (int trial = 0; trial < 60; ++trial) {
        const int rows = 2 + trial % 7, cols = 2 + (trial * 3) % 9;
        const auto mode = static_cast<check::Lengths>(trial % 4);
        const double unit = trial % 8 == 0 ? 2.5 : 1.0;  // BFS path scales hop counts
        Graph g = check::random_grid(rng, rows, cols, 0.25, 0.85, mode, unit);
        compare_all_pairs(g, 1);
        compare_all_pairs(g, 2);
    }

    // Subset of sources/targets with duplicates, in arbitrary order.
    {
        Graph g = check::random_grid(rng, 8, 9, 0.2, 0.9, check::Lengths::Real);
        const auto ref = check::floyd_warshall(g);
        const int n = g.n();
        std::vector<std::int32_t> src{5, 0, 5, 71}, tgt{3, 3, 70, 0, 12};
        const auto d = warehouse::distance_matrix(g.view(), src.data(), 4, tgt.data(), 5, 0);
        bool ok = true;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 5; ++j) ok = ok && check::close(d(i, j), ref[src[i] * n + tgt[j]]);
        CHECK(ok);
    }

    // Big enough to take the threaded branch: 2 threads == 1 thread exactly.
    for (auto mode : {check::Lengths::Unit, check::Lengths::Real, check::Lengths::Dyadic}) {
        Graph g = check::random_grid(rng, 120, 120, 0.2, 0.95, mode);
        const int n = g.n();
        std::vector<std::int32_t> src, tgt;
        for (int v = 0; v < n; v += 37) src.push_back(v);
        for (int v = 0; v < n; v += 5) tgt.push_back(v);
        const auto a = warehouse::distance_matrix(g.view(), src.data(), src.size(), tgt.data(), tgt.size(), 1);
        const auto b = warehouse::distance_matrix(g.view(), src.data(), src.size(), tgt.data(), tgt.size(), 2);
        CHECK((a.array() == b.array() || (a.array().isInf() && b.array().isInf())).all());
    }

    // Empty inputs and zero-length edges.
    {
        Graph g;
        g.indptr = {0, 1, 2, 2};
        g.indices = {1, 2};
        g.lengths = {0.0, 0.0};
        std::vector<std::int32_t> s{0, 2}, t{2, 0};
        const auto d = warehouse::distance_matrix(g.view(), s.data(), 2, t.data(), 2, 0);
        // 0 -> 1 -> 2 with zero lengths: all-equal lengths of 0 take the BFS branch.
        CHECK(d(0, 0) == 0.0 && d(0, 1) == 0.0 && d(1, 0) == 0.0 && std::isinf(d(1, 1)));
        const auto e = warehouse::distance_matrix(g.view(), s.data(), 0, t.data(), 2, 0);
        CHECK(e.rows() == 0 && e.cols() == 2);
    }
    return check::report("test_distance_matrix");
}
