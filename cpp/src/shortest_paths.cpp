// Batched optimal paths: queries are grouped by goal; one reverse search per
// distinct goal (on the transposed graph) gives every node's distance to that
// goal, then each path is a greedy descent from its start (PERFORMANCE.md).
#include <algorithm>
#include <functional>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

#include "ids.hpp"
#include "lengths.hpp"
#include "parallel.hpp"
#include "warehouse/routing.hpp"

namespace warehouse {
namespace {

using detail::SearchKind;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int32_t kUnreached = std::numeric_limits<std::int32_t>::max();

// Reverse adjacency: the in-edges of v are (from[k], len[k], w[k]) for k in
// indptr[v] .. indptr[v+1], in increasing forward edge order.
struct Transpose {
    std::vector<std::int32_t> indptr, from, w;
    std::vector<double> len;
};

Transpose transpose(const CsrGraph& g, const detail::LengthModel& lm) {
    Transpose t;
    t.indptr.assign(g.n + 1, 0);
    for (std::int64_t e = 0; e < g.m; ++e) ++t.indptr[g.indices[e] + 1];
    for (std::int64_t v = 0; v < g.n; ++v) t.indptr[v + 1] += t.indptr[v];
    t.from.resize(g.m);
    if (lm.kind == SearchKind::Dial) t.w.resize(g.m);
    if (lm.kind == SearchKind::Heap) t.len.resize(g.m);
    std::vector<std::int32_t> fill(t.indptr.begin(), t.indptr.end() - 1);
    for (std::int32_t v = 0; v < g.n; ++v) {
        for (std::int32_t e = g.indptr[v]; e < g.indptr[v + 1]; ++e) {
            const std::int32_t k = fill[g.indices[e]]++;
            t.from[k] = v;
            if (lm.kind == SearchKind::Dial) t.w[k] = lm.w[e];
            if (lm.kind == SearchKind::Heap) t.len[k] = g.lengths[e];
        }
    }
    return t;
}

struct Workspace {
    std::vector<std::int32_t> hop;        // BFS: hops to the goal (-1 = not reached); Dial: integer distance
    std::vector<double> dist;             // Heap: distance to the goal
    std::vector<std::int32_t> order;      // Dial/Heap: settle rank, -1 = not settled
    std::vector<std::int32_t> touched;    // nodes to reset (BFS: the queue)
    std::vector<std::uint8_t> is_start;   // starts of the current group
    std::vector<std::pair<double, std::int32_t>> heap;
    detail::DialQueue dial;
};

struct Problem {
    const CsrGraph& g;
    const Transpose& rev;
    const detail::LengthModel& lm;
    const std::uint8_t* allowed;
};

// May the search pass *through* v (i.e. continue beyond it)? Only the goal and
// allowed nodes; a disallowed start is reached but never expanded.
inline bool expandable(const Problem& p, std::int32_t v, std::int32_t goal) {
    return p.allowed == nullptr || p.allowed[v] != 0 || v == goal;
}

void reverse_bfs(const Problem& p, std::int32_t goal, std::int64_t n_starts, Workspace& ws) {
    auto& hop = ws.hop;
    auto& queue = ws.touched;
    queue.clear();
    hop[goal] = 0;
    queue.push_back(goal);
    std::int64_t found = ws.is_start[goal];
    for (std::size_t head = 0; head < queue.size() && found < n_starts; ++head) {
        const std::int32_t v = queue[head];
        if (!expandable(p, v, goal)) continue;
        const std::int32_t next = hop[v] + 1;
        for (std::int32_t k = p.rev.indptr[v], end = p.rev.indptr[v + 1]; k < end; ++k) {
            const std::int32_t u = p.rev.from[k];
            if (hop[u] < 0) {
                hop[u] = next;
                queue.push_back(u);
                found += ws.is_start[u];
            }
        }
    }
}

void reverse_dial(const Problem& p, std::int32_t goal, std::int64_t n_starts, Workspace& ws) {
    auto& dist = ws.hop;
    auto& order = ws.order;
    auto& touched = ws.touched;
    auto& q = ws.dial;
    touched.clear();
    q.reset(p.lm.max_w);
    dist[goal] = 0;
    touched.push_back(goal);
    q.push(goal, 0);
    std::int64_t found = 0;
    std::int32_t rank = 0;
    for (std::int32_t cur = q.next(0); cur >= 0 && found < n_starts; cur = q.next(cur + 1)) {
        auto& bucket = q.bucket(cur);
        for (std::size_t i = 0; i < bucket.size() && found < n_starts; ++i) {  // grows on zero lengths
            const std::int32_t v = bucket[i];
            if (order[v] >= 0 || dist[v] != cur) continue;
            order[v] = rank++;
            found += ws.is_start[v];
            if (!expandable(p, v, goal)) continue;
            for (std::int32_t k = p.rev.indptr[v], end = p.rev.indptr[v + 1]; k < end; ++k) {
                const std::int32_t u = p.rev.from[k];
                const std::int32_t nd = cur + p.rev.w[k];
                if (nd < dist[u]) {
                    if (dist[u] == kUnreached) touched.push_back(u);
                    dist[u] = nd;
                    q.push(u, nd);
                }
            }
        }
        q.clear(cur);
    }
}

void reverse_dijkstra(const Problem& p, std::int32_t goal, std::int64_t n_starts, Workspace& ws) {
    auto& dist = ws.dist;
    auto& order = ws.order;
    auto& heap = ws.heap;
    auto& touched = ws.touched;
    const std::greater<std::pair<double, std::int32_t>> later;
    touched.clear();
    heap.clear();
    dist[goal] = 0.0;
    touched.push_back(goal);
    heap.emplace_back(0.0, goal);
    std::int64_t found = 0;
    std::int32_t rank = 0;
    while (!heap.empty() && found < n_starts) {
        std::pop_heap(heap.begin(), heap.end(), later);
        const auto [d, v] = heap.back();
        heap.pop_back();
        if (order[v] >= 0) continue;
        order[v] = rank++;
        found += ws.is_start[v];
        if (!expandable(p, v, goal)) continue;
        for (std::int32_t k = p.rev.indptr[v], end = p.rev.indptr[v + 1]; k < end; ++k) {
            const std::int32_t u = p.rev.from[k];
            const double nd = d + p.rev.len[k];
            if (nd < dist[u]) {
                if (dist[u] == kInf) touched.push_back(u);
                dist[u] = nd;
                heap.emplace_back(nd, u);
                std::push_heap(heap.begin(), heap.end(), later);
            }
        }
    }
}

// Is forward edge e = (v -> u) the next step of a shortest path to the goal?
inline bool on_shortest_path(const Problem& p, const Workspace& ws, std::int32_t v, std::int32_t u, std::int32_t e) {
    switch (p.lm.kind) {
        case SearchKind::Bfs: return ws.hop[u] >= 0 && ws.hop[u] == ws.hop[v] - 1;
        case SearchKind::Dial:
            return ws.order[u] >= 0 && ws.order[u] < ws.order[v] && ws.hop[u] + p.lm.w[e] == ws.hop[v];
        case SearchKind::Heap:
            return ws.order[u] >= 0 && ws.order[u] < ws.order[v] && ws.dist[u] + p.g.lengths[e] == ws.dist[v];
    }
    return false;
}

// Appends the path start -> goal (both included) to out; nothing if unreachable.
void descend(const Problem& p, std::int32_t start, std::int32_t goal, const Workspace& ws,
             std::vector<std::int32_t>& out) {
    const CsrGraph& g = p.g;
    if (p.lm.kind == SearchKind::Bfs ? ws.hop[start] < 0 : ws.order[start] < 0) return;
    std::int32_t v = start;
    out.push_back(v);
    while (v != goal) {
        std::int32_t next = -1;
        for (std::int32_t e = g.indptr[v], end = g.indptr[v + 1]; e < end && next < 0; ++e) {
            const std::int32_t u = g.indices[e];
            if (expandable(p, u, goal) && on_shortest_path(p, ws, v, u, e)) next = u;
        }
        if (next < 0) throw std::logic_error("shortest_paths: descent found no successor (internal error)");
        v = next;
        out.push_back(v);
    }
}

}  // namespace

PathBatch shortest_paths(const CsrGraph& g, const std::int32_t* starts, const std::int32_t* goals,
                         std::int64_t count, const std::uint8_t* allowed, int threads) {
    validate_csr(g);
    if (count < 0) throw std::invalid_argument("negative path count");
    detail::check_ids("starts", starts, count, g.n);
    detail::check_ids("goals", goals, count, g.n);
    if (threads < 0) throw std::invalid_argument("threads must be >= 0 (0 = all hardware threads)");

    PathBatch batch;
    batch.offsets.assign(count + 1, 0);
    if (count == 0) return batch;

    const detail::LengthModel lm = detail::length_model(g);
    const Transpose rev = transpose(g, lm);
    const Problem problem{g, rev, lm, allowed};

    // Queries sorted by goal (stable: ties keep query order) -> groups.
    std::vector<std::int64_t> by_goal(count);
    std::iota(by_goal.begin(), by_goal.end(), 0);
    std::stable_sort(by_goal.begin(), by_goal.end(),
                     [&](std::int64_t a, std::int64_t b) { return goals[a] < goals[b]; });
    std::vector<std::int64_t> group_begin;
    for (std::int64_t i = 0; i < count; ++i)
        if (i == 0 || goals[by_goal[i]] != goals[by_goal[i - 1]]) group_begin.push_back(i);
    const std::int64_t n_groups = static_cast<std::int64_t>(group_begin.size());
    group_begin.push_back(count);

    const double factor = lm.kind == SearchKind::Bfs ? 1.0 : lm.kind == SearchKind::Dial ? 2.0 : 4.0;
    const double per_search = (5.0 * g.n + 2.0 * g.m) * factor;
    const int workers = detail::resolve_workers(threads, n_groups, per_search * n_groups);
    std::vector<Workspace> spaces(workers);
    for (auto& ws : spaces) {
        ws.is_start.assign(g.n, 0);
        switch (lm.kind) {
            case SearchKind::Bfs: ws.hop.assign(g.n, -1); break;
            case SearchKind::Dial: ws.hop.assign(g.n, kUnreached), ws.order.assign(g.n, -1); break;
            case SearchKind::Heap: ws.dist.assign(g.n, kInf), ws.order.assign(g.n, -1); break;
        }
    }

    std::vector<std::vector<std::int32_t>> paths(count);
    detail::parallel_for(n_groups, workers, [&](std::int64_t grp, int w) {
        Workspace& ws = spaces[w];
        const std::int32_t goal = goals[by_goal[group_begin[grp]]];
        std::int64_t n_starts = 0;
        for (std::int64_t i = group_begin[grp]; i < group_begin[grp + 1]; ++i) {
            const std::int32_t s = starts[by_goal[i]];
            if (!ws.is_start[s]) ++n_starts;
            ws.is_start[s] = 1;
        }
        switch (lm.kind) {
            case SearchKind::Bfs: reverse_bfs(problem, goal, n_starts, ws); break;
            case SearchKind::Dial: reverse_dial(problem, goal, n_starts, ws); break;
            case SearchKind::Heap: reverse_dijkstra(problem, goal, n_starts, ws); break;
        }
        for (std::int64_t i = group_begin[grp]; i < group_begin[grp + 1]; ++i) {
            const std::int64_t q = by_goal[i];
            descend(problem, starts[q], goal, ws, paths[q]);
        }
        for (std::int64_t i = group_begin[grp]; i < group_begin[grp + 1]; ++i) ws.is_start[starts[by_goal[i]]] = 0;
        for (std::int32_t v : ws.touched) {
            switch (lm.kind) {
                case SearchKind::Bfs: ws.hop[v] = -1; break;
                case SearchKind::Dial: ws.hop[v] = kUnreached, ws.order[v] = -1; break;
                case SearchKind::Heap: ws.dist[v] = kInf, ws.order[v] = -1; break;
            }
        }
    });

    std::int64_t total = 0;
    for (std::int64_t q = 0; q < count; ++q) {
        total += static_cast<std::int64_t>(paths[q].size());
        batch.offsets[q + 1] = total;
    }
    batch.nodes.reserve(total);
    for (auto& path : paths) batch.nodes.insert(batch.nodes.end(), path.begin(), path.end());
    return batch;
}

}  // namespace warehouse
