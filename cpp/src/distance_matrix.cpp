// Multi-source distances: on aisle-like graphs through the contracted junction
// graph (junction_matrix.hpp); otherwise one search per source (BFS, Dial or
// heap Dijkstra, see lengths.hpp) or per exit junction (chains.hpp), each
// stopping as soon as every distinct target is settled.
#include <algorithm>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "chains.hpp"
#include "ids.hpp"
#include "junction_matrix.hpp"
#include "lengths.hpp"
#include "parallel.hpp"
#include "warehouse/routing.hpp"

namespace warehouse {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr std::int32_t kUnreached = std::numeric_limits<std::int32_t>::max();

struct Workspace {
    std::vector<std::int32_t> hop;      // BFS: -1 = not reached; Dial: integer distance
    detail::DialQueue dial;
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

void dial_row(const CsrGraph& g, const detail::LengthModel& lm, std::int32_t src, const Targets& tg, Workspace& ws,
              double* row) {
    auto& dist = ws.hop;
    auto& settled = ws.settled;
    auto& touched = ws.touched;
    auto& q = ws.dial;
    const std::int32_t* w = lm.w.data();
    touched.clear();
    q.reset(lm.max_w);
    dist[src] = 0;
    touched.push_back(src);
    q.push(src, 0);
    std::int64_t found = 0;
    for (std::int32_t cur = q.next(0); cur >= 0 && found < tg.distinct; cur = q.next(cur + 1)) {
        auto& bucket = q.bucket(cur);
        for (std::size_t i = 0; i < bucket.size() && found < tg.distinct; ++i) {  // grows on zero lengths
            const std::int32_t v = bucket[i];
            if (settled[v] || dist[v] != cur) continue;
            settled[v] = 1;
            found += tg.is_target[v];
            for (std::int32_t e = g.indptr[v], end = g.indptr[v + 1]; e < end; ++e) {
                const std::int32_t u = g.indices[e];
                const std::int32_t nd = cur + w[e];
                if (nd < dist[u]) {
                    if (dist[u] == kUnreached) touched.push_back(u);
                    dist[u] = nd;
                    q.push(u, nd);
                }
            }
        }
        q.clear(cur);
    }
    for (std::int64_t j = 0; j < tg.count; ++j) {
        const std::int32_t t = tg.ids[j];
        row[j] = settled[t] ? dist[t] * lm.unit : kInf;
    }
    for (std::int32_t v : touched) {
        dist[v] = kUnreached;
        settled[v] = 0;
    }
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

// Runs one search per node of `from` (count of them) and writes row r of the
// row-major [count, tg.count] buffer `rows`.
void search_rows(const CsrGraph& g, const detail::LengthModel& lm, const Targets& tg, const std::int32_t* from,
                 std::int64_t count, int threads, double* rows) {
    using detail::SearchKind;
    // Rough cost per full search (ns): ~5 per node visit and ~2 per edge scan for
    // BFS, twice that for Dial's buckets, about four times for the binary heap.
    const double factor = lm.kind == SearchKind::Bfs ? 1.0 : lm.kind == SearchKind::Dial ? 2.0 : 4.0;
    const double per_search = (5.0 * g.n + 2.0 * g.m) * factor;
    const int workers = detail::resolve_workers(threads, count, per_search * count);
    std::vector<Workspace> spaces(workers);
    for (auto& ws : spaces) {
        if (lm.kind == SearchKind::Bfs) {
            ws.hop.assign(g.n, -1);
        } else if (lm.kind == SearchKind::Dial) {
            ws.hop.assign(g.n, kUnreached);
            ws.settled.assign(g.n, 0);
        } else {
            ws.dist.assign(g.n, kInf);
            ws.settled.assign(g.n, 0);
        }
    }
    detail::parallel_for(count, workers, [&](std::int64_t i, int w) {
        double* row = rows + i * tg.count;
        switch (lm.kind) {
            case SearchKind::Bfs: bfs_row(g, from[i], lm.unit, tg, spaces[w], row); break;
            case SearchKind::Dial: dial_row(g, lm, from[i], tg, spaces[w], row); break;
            case SearchKind::Heap: dijkstra_row(g, from[i], tg, spaces[w], row); break;
        }
    });
}

}  // namespace

RowMatrixXd distance_matrix(const CsrGraph& g, const std::int32_t* sources, std::int64_t n_sources,
                            const std::int32_t* targets, std::int64_t n_targets, int threads) {
    validate_csr(g);
    if (n_sources < 0 || n_targets < 0) throw std::invalid_argument("negative sources/targets count");
    detail::check_ids("sources", sources, n_sources, g.n);
    detail::check_ids("targets", targets, n_targets, g.n);
    if (threads < 0) throw std::invalid_argument("threads must be >= 0 (0 = all hardware threads)");

    RowMatrixXd out(n_sources, n_targets);
    if (n_sources == 0 || n_targets == 0) return out;

    const detail::LengthModel lm = detail::length_model(g);

    // Aisle graphs, first choice: no search on the full graph at all, only
    // Floyd-Warshall among the junctions (junction_matrix.hpp).
    if (detail::junction_matrix(g, lm, sources, n_sources, targets, n_targets, threads, out.data())) return out;

    Targets tg{targets, n_targets, std::vector<std::uint8_t>(g.n, 0)};
    for (std::int64_t j = 0; j < n_targets; ++j) {
        if (!tg.is_target[targets[j]]) ++tg.distinct;
        tg.is_target[targets[j]] = 1;
    }

    // Otherwise: search from the few junctions the sources exit through, then
    // combine (chains.hpp). Only worth planning for many sources.
    constexpr std::int64_t kMinChainSources = 32;
    detail::ChainPlan plan;
    if (n_sources >= kMinChainSources) plan = detail::plan_chains(g, sources, n_sources);
    if (!plan.use) {
        search_rows(g, lm, tg, sources, n_sources, threads, out.data());
        return out;
    }
    const auto n_junctions = static_cast<std::int64_t>(plan.junctions.size());
    std::vector<double> from_junction(static_cast<std::size_t>(n_junctions) * n_targets);
    search_rows(g, lm, tg, plan.junctions.data(), n_junctions, threads, from_junction.data());

    // Target slots of each node, for the along-chain hits (targets may repeat).
    std::vector<std::int64_t> slot_begin(g.n + 1, 0);
    for (std::int64_t j = 0; j < n_targets; ++j) ++slot_begin[targets[j] + 1];
    for (std::int64_t v = 0; v < g.n; ++v) slot_begin[v + 1] += slot_begin[v];
    std::vector<std::int64_t> slots(n_targets), fill(slot_begin.begin(), slot_begin.end() - 1);
    for (std::int64_t j = 0; j < n_targets; ++j) slots[fill[targets[j]]++] = j;

    const int workers = detail::resolve_workers(threads, n_sources, 1.0 * n_sources * n_targets * 2);
    detail::parallel_for(n_sources, workers, [&](std::int64_t i, int) {
        double* row = out.data() + i * n_targets;
        std::fill(row, row + n_targets, kInf);
        for (std::int64_t k = plan.exit_begin[i]; k < plan.exit_begin[i + 1]; ++k) {
            const double c = plan.exit_cost[k];
            const double* t = from_junction.data() + plan.exit_junction[k] * n_targets;
            for (std::int64_t j = 0; j < n_targets; ++j) row[j] = std::min(row[j], c + t[j]);
        }
        for (std::int64_t k = plan.direct_begin[i]; k < plan.direct_begin[i + 1]; ++k) {
            const std::int32_t v = plan.direct_node[k];
            for (std::int64_t q = slot_begin[v]; q < slot_begin[v + 1]; ++q)
                row[slots[q]] = std::min(row[slots[q]], plan.direct_cost[k]);
        }
    });
    return out;
}

}  // namespace warehouse
