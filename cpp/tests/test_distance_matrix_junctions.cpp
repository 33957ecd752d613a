// The contracted-junction path of distance_matrix (src/junction_matrix.hpp) on
// aisle-like graphs: chains between junctions, one-way chains and single odd
// edges, dead-end spurs, junction-free cycles, parallel edges, self-loops, zero
// lengths. It must fire, match Floyd-Warshall, and be bit-identical to the plain
// per-source searches whenever lengths are equal or on a common quantum.
#include <algorithm>
#include <cmath>

#include "../src/junction_matrix.hpp"
#include "../src/lengths.hpp"
#include "aisle_graphs.hpp"
#include "check.hpp"

using check::Graph;
using aisle_graphs::Edge;
using aisle_graphs::from_edges;

namespace {

// Random junctions joined by random chains, plus the odd structures above.
Graph aisle_graph(std::mt19937& rng, check::Lengths mode, double unit) {
    return aisle_graphs::random_aisle_graph(rng, mode, unit, {8, 12, 4, 5});
}

// PTG-like: `cross` horizontal cross-aisles of `width` cells, joined every
// other column by vertical aisles of `depth` cells.
Graph ptg_like(int cross, int width, int depth, double pitch_x, double pitch_y) {
    std::vector<Edge> edges;
    auto both = [&](int a, int b, double l) { edges.push_back({a, b, l}), edges.push_back({b, a, l}); };
    int n = cross * width;
    for (int r = 0; r < cross; ++r)
        for (int c = 0; c + 1 < width; ++c) both(r * width + c, r * width + c + 1, pitch_x);
    for (int r = 0; r + 1 < cross; ++r) {
        for (int c = 0; c < width; c += 2) {
            int prev = r * width + c;
            for (int k = 0; k < depth; ++k) both(prev, n, pitch_y), prev = n++;
            both(prev, (r + 1) * width + c, pitch_y);
        }
    }
    return from_edges(n, edges);
}

// distance_matrix with one source at a time never takes a shortcut.
std::vector<double> plain_rows(const Graph& g, const std::vector<std::int32_t>& src,
                               const std::vector<std::int32_t>& tgt) {
    std::vector<double> out;
    for (std::int32_t s : src) {
        const auto row = warehouse::distance_matrix(g.view(), &s, 1, tgt.data(), tgt.size(), 1);
        out.insert(out.end(), row.data(), row.data() + row.size());
    }
    return out;
}

bool fires(const Graph& g, const std::vector<std::int32_t>& src, const std::vector<std::int32_t>& tgt) {
    const auto lm = warehouse::detail::length_model(g.view());
    std::vector<double> out(src.size() * tgt.size());
    return warehouse::detail::junction_matrix(g.view(), lm, src.data(), src.size(), tgt.data(), tgt.size(), 1,
                                              out.data());
}

bool identical(const warehouse::RowMatrixXd& d, const std::vector<double>& ref) {
    if (static_cast<std::size_t>(d.size()) != ref.size()) return false;
    for (std::size_t i = 0; i < ref.size(); ++i)
        if (!(d.data()[i] == ref[i])) return false;
    return true;
}

}  // namespace

int main() {
    std::mt19937 rng(777);
    int fired = 0, trials = 0;
    for (int trial = 0; trial < 600; ++trial) {
        const auto mode = static_cast<check::Lengths>(trial % 4);
        const double unit = trial % 12 == 0 ? 2.5 : trial % 12 == 4 ? 0.0 : 1.0;  // BFS scaling, all-zero lengths
        Graph g = aisle_graph(rng, mode, unit);
        const int n = g.n();
        if (n < 33) continue;
        ++trials;
        std::vector<std::int32_t> all(n);
        for (int v = 0; v < n; ++v) all[v] = v;
        const bool used = fires(g, all, all);
        fired += used;
        const auto ref = check::floyd_warshall(g);
        const bool exact = mode != check::Lengths::Real;  // equal lengths or a common quantum

        const auto d = warehouse::distance_matrix(g.view(), all.data(), n, all.data(), n, trial % 3);
        bool ok = true;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) ok = ok && check::close(d(i, j), ref[i * n + j]);
        CHECK(ok);
        if (exact) CHECK(identical(d, plain_rows(g, all, all)));

        // Shuffled sources with repeats, random repeated targets.
        std::vector<std::int32_t> src(all), tgt;
        std::shuffle(src.begin(), src.end(), rng);
        src.push_back(src.front());
        for (int j = 0; j < n / 2; ++j) tgt.push_back(static_cast<std::int32_t>(rng() % n));
        tgt.push_back(tgt.front());
        const auto e = warehouse::distance_matrix(g.view(), src.data(), src.size(), tgt.data(), tgt.size(), 1);
        bool ok2 = true;
        for (std::size_t i = 0; i < src.size(); ++i)
            for (std::size_t j = 0; j < tgt.size(); ++j) ok2 = ok2 && check::close(e(i, j), ref[src[i] * n + tgt[j]]);
        CHECK(ok2);
        if (exact) CHECK(identical(e, plain_rows(g, src, tgt)));
    }
    std::printf("junction path used in %d of %d aisle graphs\n", fired, trials);
    CHECK(trials > 200);
    CHECK(fired > trials / 2);

    // PTG-like layouts in metres (Dial) and in cells (BFS), big enough for the
    // threaded rows: 2 threads == 1 thread == plain searches, bit for bit.
    const double pitches[2][2] = {{1.0, 1.0}, {0.9375, 1.5}};
    for (const auto& pitch : pitches) {
        const Graph g = ptg_like(6, 61, 13, pitch[0], pitch[1]);
        const int n = g.n();
        std::vector<std::int32_t> src;
        for (int v = n - 1; v >= 0; --v) src.push_back(v);
        CHECK(fires(g, src, src));
        const auto a = warehouse::distance_matrix(g.view(), src.data(), src.size(), src.data(), src.size(), 1);
        const auto b = warehouse::distance_matrix(g.view(), src.data(), src.size(), src.data(), src.size(), 2);
        CHECK((a.array() == b.array()).all());
        std::vector<std::int32_t> some(src.begin(), src.begin() + 40);
        some.push_back(src.back());
        const auto p = plain_rows(g, some, src);
        bool same = true;
        for (std::size_t i = 0; i + 1 < some.size(); ++i)
            for (std::size_t j = 0; j < src.size(); ++j) same = same && a(i, j) == p[i * src.size() + j];
        for (std::size_t j = 0; j < src.size(); ++j) same = same && a(src.size() - 1, j) == p[40 * src.size() + j];
        CHECK(same);
    }

    // Grids (every node a junction) and few sources decline.
    {
        Graph g = check::random_grid(rng, 12, 12, 0.0, 1.0, check::Lengths::Unit);
        std::vector<std::int32_t> all(g.n());
        for (int v = 0; v < g.n(); ++v) all[v] = v;
        CHECK(!fires(g, all, all));
        const Graph h = ptg_like(3, 9, 6, 1.0, 1.0);
        std::vector<std::int32_t> few(all.begin(), all.begin() + 31);
        CHECK(!fires(h, few, few));
    }
    return check::report("test_distance_matrix_junctions");
}
