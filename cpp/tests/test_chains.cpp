// The chain shortcut of distance_matrix (src/chains.hpp) on aisle-like graphs:
// junctions joined by chains, with one-way chains, one-way single edges, dead-end
// spurs, junction-free cycles, parallel edges, self-loops and zero lengths;
// every result must equal Floyd-Warshall, and the shortcut must actually fire.
#include <algorithm>

#include "../src/chains.hpp"
#include "aisle_graphs.hpp"
#include "check.hpp"

using check::Graph;

namespace {

check::Graph aisle_graph(std::mt19937& rng, check::Lengths mode) {
    return aisle_graphs::random_aisle_graph(rng, mode, 1.0, {6, 7, 3, 4});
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
