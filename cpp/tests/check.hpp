// Minimal test support for the ctest executables: CHECK records a failure and
// carries on; main returns report().
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <random>
#include <stdexcept>
#include <vector>

#include "warehouse/routing.hpp"

namespace check {

inline int failures = 0;
inline int checks = 0;

#define CHECK(cond)                                                               \
    do {                                                                          \
        ++check::checks;                                                          \
        if (!(cond)) {                                                            \
            ++check::failures;                                                    \
            std::fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                         \
    } while (0)

// True when f() throws std::invalid_argument.
inline bool rejects(const std::function<void()>& f) {
    try {
        f();
    } catch (const std::invalid_argument&) {
        return true;
    } catch (...) {
        return false;
    }
    return false;
}

inline int report(const char* name) {
    std::printf("%s: %d checks, %d failures\n", name, checks, failures);
    return failures == 0 ? 0 : 1;
}

// An owning CSR graph for tests.
struct Graph {
    std::vector<std::int32_t> indptr{0}, indices;
    std::vector<double> lengths;
    warehouse::CsrGraph view() const {
        return {indptr.data(), indices.data(), lengths.data(), static_cast<std::int64_t>(indptr.size()) - 1,
                static_cast<std::int64_t>(indices.size())};
    }
    std::int32_t n() const { return static_cast<std::int32_t>(indptr.size()) - 1; }
};

// How random_grid picks edge lengths; each mode exercises one search kind.
enum class Lengths {
    Unit,     // all equal (`unit`): BFS
    Real,     // uniform in [1, 4): binary-heap Dijkstra
    Dyadic,   // from {0.625, 0.9375, 1, 1.5} (PTG pitches): Dial, quantum 1/16
    Decimal,  // from {0, 0.1, 0.3, 1.2}, zero lengths included: Dial, quantum 0.1
};

inline double draw_length(std::mt19937& rng, Lengths mode, double unit) {
    static const double dyadic[4] = {0.625, 0.9375, 1.0, 1.5};
    static const double decimal[4] = {0.0, 0.1, 0.3, 1.2};
    switch (mode) {
        case Lengths::Unit: return unit;
        case Lengths::Real: return std::uniform_real_distribution<double>(1.0, 4.0)(rng);
        case Lengths::Dyadic: return dyadic[rng() % 4];
        case Lengths::Decimal: return decimal[rng() % 4];
    }
    return unit;
}

// A random rows x cols grid graph: blocked cells have no edges; each adjacent
// free pair gets an edge each way with probability p_edge (so some are one-way).
inline Graph random_grid(std::mt19937& rng, int rows, int cols, double p_block, double p_edge, Lengths mode,
                         double unit = 1.0) {
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    std::vector<char> blocked(rows * cols);
    for (auto& b : blocked) b = u01(rng) < p_block;
    Graph g;
    const int dr[4] = {-1, 0, 0, 1}, dc[4] = {0, -1, 1, 0};
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            if (!blocked[r * cols + c]) {
                for (int k = 0; k < 4; ++k) {
                    const int nr = r + dr[k], nc = c + dc[k];
                    if (nr < 0 || nr >= rows || nc < 0 || nc >= cols || blocked[nr * cols + nc]) continue;
                    if (u01(rng) >= p_edge) continue;
                    g.indices.push_back(nr * cols + nc);
                    g.lengths.push_back(draw_length(rng, mode, unit));
                }
            }
            g.indptr.push_back(static_cast<std::int32_t>(g.indices.size()));
        }
    }
    return g;
}

// All-pairs reference by Floyd-Warshall (parallel edges: the shorter counts).
inline std::vector<double> floyd_warshall(const Graph& g) {
    const int n = g.n();
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> d(static_cast<std::size_t>(n) * n, inf);
    for (int v = 0; v < n; ++v) {
        d[v * n + v] = 0.0;
        for (int e = g.indptr[v]; e < g.indptr[v + 1]; ++e) {
            double& slot = d[v * n + g.indices[e]];
            if (g.lengths[e] < slot) slot = g.lengths[e];
        }
    }
    for (int k = 0; k < n; ++k)
        for (int i = 0; i < n; ++i)
            if (d[i * n + k] < inf)
                for (int j = 0; j < n; ++j)
                    if (d[i * n + k] + d[k * n + j] < d[i * n + j]) d[i * n + j] = d[i * n + k] + d[k * n + j];
    return d;
}

inline bool close(double a, double b) {
    if (a == b) return true;  // both inf
    return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b));
}

}  // namespace check
