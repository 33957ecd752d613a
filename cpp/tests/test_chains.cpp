// The chain shortcut of distance_matrix (src/chains.hpp) on aisle-like graphs:
// junctions joined by chains, with one-way chains, one-way single edges, dead-end
// spurs, junction-free cycles, parallel edges, self-loops and zero lengths;
// every result must equal Floyd-Warshall, and the shortcut must actually fire.
#include <algorithm>

#include "../src/chains.hpp"
#include "check.hpp"

using check::Graph;

namespace {

struct Edge {
    int a, b;
    double len;
};

Graph from_edges(int n, std::vector<Edge> edges) {
    std::stable_sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.a < y.a; });
    Graph g;
    g.indptr.assign(n + 1, 0);
    for (const auto& e : edges) ++g.indptr[e.a + 1];
    for (int v = 0; v < n; ++v) g.indptr[v + 1] += g.indptr[v];
    for (const auto& e : edges) g.indices.push_back(e.b), g.lengths.push_back(e.len);
    return g;
}

Graph aisle_graph(std::mt19937& rng, check::Lengths mode) {
    std::uniform_int_distribution<int> pct(0, 99);
    const int junctions = 3 + rng() % 6;
    int n = junctions;
    std::vector<Edge> edges;
    auto len = [&] { return check::draw_length(rng, mode, 1.0); };
    auto link = [&](int a, int b, int how) {  // 0 both ways, 1 a->b, 2 b->a
        if (how != 2) edges.push_back({a, b, len()});
        if (how != 1) edges.push_back({b, a, len()});
    };
    auto chain_how = [&] { const int p = pct(rng); return p < 70 ? 0 : p < 85 ? 1 : 2; };
    const int chains = junctions + rng() % (2 * junctions);
    for (int c = 0; c < chains; ++c) {
        const int a = rng() % junctions, b = rng() % junctions;
        const int inner = rng() % 7;
        const int how = chain_how();
        int prev = a;
        for (int k = 0; k < inner; ++k) {
            const int v = n++;
            link(prev, v, pct(rng) < 10 ? chain_how() : how);  // sometimes a single odd edge
            prev = v;
        }
        link(prev, b, how);
    }
    if (pct(rng) < 50) {  // a dead-end spur
        int prev = rng() % junctions;
        for (int k = 0; k < 3; ++k) link(prev, n, chain_how()), prev = n++;
    }
    if (pct(rng) < 40) {  // a junction-free cycle component
        const int first = n, size = 3 + rng() % 4;
        for (int k = 0; k < size; ++k) link(first + k, first + (k + 1) % size, chain_how());
        n += size;
    }
    if (pct(rng) < 30 && !edges.empty()) edges.push_back(edges[rng() % edges.size()]);  // parallel edge
    if (pct(rng) < 20 && !edges.empty()) edges.back().len += 0.5;                       // ... maybe longer
    if (pct(rng) < 20) {
        const int v = rng() % n;
        edges.push_back({v, v, len()});  // self-loop
    }
    return from_edges(n, edges);
}

}  // namespace

int main() {
    std::mt19937 rng(4242);
    int shortcut_used = 0, trials = 0;
    for (int trial = 0; trial < 400; ++trial) {
        const auto mode = static_cast<check::Lengths>(trial % 4);
        Graph g = aisle_graph(rng, mode);
        const int n = g.n();
        if (n < 33) continue;  // the shortcut needs >= 32 sources
        ++trials;
        std::vector<std::int32_t> all(n);
        for (int v = 0; v < n; ++v) all[v] = v;
        shortcut_used += warehouse::detail::plan_chains(g.view(), all.data(), n).use;
        const auto ref = check::floyd_warshall(g);
        // All pairs, and a shuffled subset with repeated targets.
        const auto d = warehouse::distance_matrix(g.view(), all.data(), n, all.data(), n, trial % 3);
        bool ok = true;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) ok = ok && check::close(d(i, j), ref[i * n + j]);
        CHECK(ok);
        std::vector<std::int32_t> src(all), tgt;
        std::shuffle(src.begin(), src.end(), rng);
        for (int j = 0; j < n / 2; ++j) tgt.push_back(static_cast<std::int32_t>(rng() % n));
        tgt.push_back(tgt.front());
        const auto e = warehouse::distance_matrix(g.view(), src.data(), n, tgt.data(), tgt.size(), 0);
        bool ok2 = true;
        for (int i = 0; i < n; ++i)
            for (std::size_t j = 0; j < tgt.size(); ++j) ok2 = ok2 && check::close(e(i, j), ref[src[i] * n + tgt[j]]);
        CHECK(ok2);
    }
    std::printf("shortcut used in %d of %d aisle graphs\n", shortcut_used, trials);
    CHECK(trials > 100);
    CHECK(shortcut_used > trials / 2);
    return check::report("test_chains");
}
