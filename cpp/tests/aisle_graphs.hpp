// Random aisle-like graphs for the chain and junction tests: junctions joined by
// chains, with one-way chains and single odd edges, dead-end spurs, junction-free
// cycles, parallel edges, self-loops and zero lengths.
#pragma once

#include <algorithm>
#include <random>
#include <vector>

#include "check.hpp"

namespace aisle_graphs {

struct Edge {
    int a, b;
    double len;
};

inline check::Graph from_edges(int n, std::vector<Edge> edges) {
    std::stable_sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.a < y.a; });
    check::Graph g;
    g.indptr.assign(n + 1, 0);
    for (const auto& e : edges) ++g.indptr[e.a + 1];
    for (int v = 0; v < n; ++v) g.indptr[v + 1] += g.indptr[v];
    for (const auto& e : edges) g.indices.push_back(e.b), g.lengths.push_back(e.len);
    return g;
}

// How big the random pieces get (each count is drawn below its bound).
struct Sizes {
    int extra_junctions;  // junctions = 3 + rng() % extra_junctions
    int chain_inner;      // inner nodes per chain < chain_inner
    int spur_length;      // nodes of a dead-end spur
    int cycle_extra;      // junction-free cycle of 3 + rng() % cycle_extra nodes
};

inline check::Graph random_aisle_graph(std::mt19937& rng, check::Lengths mode, double unit, const Sizes& s) {
    std::uniform_int_distribution<int> pct(0, 99);
    const int junctions = 3 + rng() % s.extra_junctions;
    int n = junctions;
    std::vector<Edge> edges;
    auto len = [&] { return check::draw_length(rng, mode, unit); };
    auto link = [&](int a, int b, int how) {  // 0 both ways, 1 a->b, 2 b->a
        if (how != 2) edges.push_back({a, b, len()});
        if (how != 1) edges.push_back({b, a, len()});
    };
    auto chain_how = [&] { const int p = pct(rng); return p < 70 ? 0 : p < 85 ? 1 : 2; };
    const int chains = junctions + rng() % (2 * junctions);
    for (int c = 0; c < chains; ++c) {
        const int a = rng() % junctions, b = rng() % junctions;
        const int inner = rng() % s.chain_inner;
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
        for (int k = 0; k < s.spur_length; ++k) link(prev, n, chain_how()), prev = n++;
    }
    if (pct(rng) < 40) {  // a junction-free cycle component
        const int first = n, size = 3 + rng() % s.cycle_extra;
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

}  // namespace aisle_graphs
