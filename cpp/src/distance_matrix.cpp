// Multi-source distances: one BFS (all lengths equal) or Dijkstra per source,
// each stopping as soon as every distinct target is settled.
#include <algorithm>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "ids.hpp"
#include "parallel.hpp"
#include "warehouse/routing.hpp"

namespace warehouse {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// True when every edge has the same length (written to *unit); BFS hop counts
// times that length are then exact shortest distances.
bool equal_lengths(const CsrGraph& g, double* unit) {
    *unit = g.m > 0 ? g.lengths[0] : 1.0;
    for (std::int64_t e = 1; e < g.m; ++e)
        if (g.lengths[e] != *unit) return false;
    return true;
}

struct Workspace {
    std::vector<std::int32_t> hop;      // BFS: -1 = not reached
    std::vector<double> dist;           // Dijkstra: +inf = not reached
    std::vector<std::uint8_t> settled;  // Dijkstra
    std::vector<std::int32_t> touched;  // nodes to reset after a source (BFS: the queue)
    std::vector<std::pair<double, std::int32_t>> heap;
};

struct Targets {
    const std::int32_t* ids;
    std::int64_t count;
    std::vector<std::uint8_t> is_target;  // [n]
    std::int64_t distinct = 0;
};

void bfs_row(const CsrGraph& g, std::int32_t src, double unit, const Targets& tg, Workspace& ws, double* row) {
    auto& hop = ws.hop;
    auto& queue = ws.touched;
    queue.clear();
    hop[src] = 0;
    queue.push_back(src);
    std::int64_t found = tg.is_target[src];
    for (std::size_t head = 0; head < queue.size() && found < tg.distinct; ++head) {
        const std::int32_t v = queue[head];
        const std::int32_t next = hop[v] + 1;
        for (std::int32_t e = g.indptr[v], end = g.indptr[v + 1]; e < end; ++e) {
            const std::int32_t u = g.indices[e];
            if (hop[u] < 0) {
                hop[u] = next;
                queue.push_back(u);
                found += tg.is_target[u];
            }
        }
    }
    for (std::int64_t j = 0; j < tg.count; ++j) {
        const std::int32_t h = hop[tg.ids[j]];
        row[j] = h < 0 ? kInf : h * unit;
    }
    for (std::int32_t v : queue) hop[v] = -1;
}

void dijkstra_row(const CsrGraph& g, std::int32_t src, const Targets& tg, Workspace& ws, double* row) {
    auto& dist = ws.dist;
    auto& settled = ws.settled;
    auto& heap = ws.heap;
    auto& touched = ws.touched;
    const std::greater<std::pair<double, std::int32_t>> later;
    touched.clear();
    heap.clear();
    dist[src] = 0.0;
    touched.push_back(src);
    heap.emplace_back(0.0, src);
    std::int64_t found = 0;
    while (!heap.empty() && found < tg.distinct) {
        std::pop_heap(heap.begin(), heap.end(), later);
        const auto [d, v] = heap.back();
        heap.pop_back();
        if (settled[v]) continue;
        settled[v] = 1;
        found += tg.is_target[v];
        for (std::int32_t e = g.indptr[v], end = g.indptr[v + 1]; e < end; ++e) {
            const std::int32_t u = g.indices[e];
            const double nd = d + g.lengths[e];
            if (nd < dist[u]) {
                if (dist[u] == kInf) touched.push_back(u);
                dist[u] = nd;
                heap.emplace_back(nd, u);
                std::push_heap(heap.begin(), heap.end(), later);
            }
        }
    }
    for (std::int64_t j = 0; j < tg.count; ++j) {
        const std::int32_t t = tg.ids[j];
        row[j] = settled[t] ? dist[t] : kInf;
    }
    for (std::int32_t v : touched) {
        dist[v] = kInf;
        settled[v] = 0;
    }
}

}  // namespace

RowMatrixXd distance_matrix(const CsrGraph& g, const std::int32_t* sources, std::int64_t n_sources,
                            const std::int32_t* targets, std::int64_t n_targets, int threads) {
    validate_csr(g);
    if (n_sources < 0 || n_targets < 0) throw std::invalid_argument("negative sources/targets count");
    detail::check_ids("sources", sources, n_sources, g.n);
    detail::check_ids("targets", targets, n_targets, g.n);

    RowMatrixXd out(n_sources, n_targets);
    if (n_sources == 0 || n_targets == 0) return out;

    Targets tg{targets, n_targets, std::vector<std::uint8_t>(g.n, 0)};
    for (std::int64_t j = 0; j < n_targets; ++j) {
        if (!tg.is_target[targets[j]]) ++tg.distinct;
        tg.is_target[targets[j]] = 1;
    }

    double unit = 1.0;
    const bool bfs = equal_lengths(g, &unit);
    // Rough cost per full search (ns): ~5 per node visit and ~2 per edge scan for
    // BFS, about four times that for Dijkstra's heap.
    const double per_search = (5.0 * g.n + 2.0 * g.m) * (bfs ? 1.0 : 4.0);
    const int workers = detail::resolve_workers(threads, n_sources, per_search * n_sources);

    std::vector<Workspace> spaces(workers);
    for (auto& ws : spaces) {
        if (bfs) {
            ws.hop.assign(g.n, -1);
        } else {
            ws.dist.assign(g.n, kInf);
            ws.settled.assign(g.n, 0);
        }
    }
    detail::parallel_for(n_sources, workers, [&](std::int64_t i, int w) {
        double* row = out.data() + i * n_targets;
        if (bfs)
            bfs_row(g, sources[i], unit, tg, spaces[w], row);
        else
            dijkstra_row(g, sources[i], tg, spaces[w], row);
    });
    return out;
}

}  // namespace warehouse
