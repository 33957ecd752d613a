#include "chains.hpp"

#include <algorithm>
#include <limits>
#include <unordered_map>

namespace warehouse::detail {
namespace {

constexpr std::int32_t kNone = -1;

// Shortest edge v -> u, or +inf if there is none.
double edge_length(const CsrGraph& g, std::int32_t v, std::int32_t u) {
    double best = std::numeric_limits<double>::infinity();
    for (std::int32_t e = g.indptr[v]; e < g.indptr[v + 1]; ++e)
        if (g.indices[e] == u && g.lengths[e] < best) best = g.lengths[e];
    return best;
}

}  // namespace

ChainPlan plan_chains(const CsrGraph& g, const std::int32_t* sources, std::int64_t n_sources) {
    ChainPlan plan;
    const std::int64_t n = g.n;
    // Undirected neighbourhood: up to two distinct other nodes, or "junction".
    std::vector<std::int32_t> nb(2 * n, kNone);
    std::vector<std::uint8_t> junction(n, 0);
    auto add = [&](std::int32_t v, std::int32_t u) {
        if (junction[v]) return;
        if (u == v) { junction[v] = 1; return; }  // self-loop
        std::int32_t* s = &nb[2 * v];
        if (s[0] == u || s[1] == u) return;
        if (s[0] == kNone) s[0] = u;
        else if (s[1] == kNone) s[1] = u;
        else junction[v] = 1;
    };
    for (std::int32_t v = 0; v < n; ++v) {
        for (std::int32_t e = g.indptr[v]; e < g.indptr[v + 1]; ++e) {
            add(v, g.indices[e]);
            add(g.indices[e], v);
        }
    }
    for (std::int64_t v = 0; v < n; ++v)
        if (nb[2 * v + 1] == kNone) junction[v] = 1;  // dead end or isolated

    std::unordered_map<std::int32_t, std::int32_t> junction_index;
    auto junction_id = [&](std::int32_t v) {
        auto it = junction_index.find(v);
        if (it != junction_index.end()) return it->second;
        const auto id = static_cast<std::int32_t>(plan.junctions.size());
        plan.junctions.push_back(v);
        junction_index.emplace(v, id);
        return id;
    };

    plan.exit_begin.assign(1, 0);
    plan.direct_begin.assign(1, 0);
    for (std::int64_t i = 0; i < n_sources; ++i) {
        const std::int32_t s = sources[i];
        plan.direct_node.push_back(s);
        plan.direct_cost.push_back(0.0);
        if (junction[s]) {
            plan.exit_junction.push_back(junction_id(s));
            plan.exit_cost.push_back(0.0);
        } else {
            for (int dir = 0; dir < 2; ++dir) {
                std::int32_t prev = s, next = nb[2 * s + dir];
                double cost = 0.0;
                for (;;) {
                    const double len = edge_length(g, prev, next);
                    if (len == std::numeric_limits<double>::infinity()) break;  // one-way against us
                    cost += len;
                    if (next == s) break;  // a junction-free cycle: walked all the way round
                    plan.direct_node.push_back(next);
                    plan.direct_cost.push_back(cost);
                    if (junction[next]) {
                        plan.exit_junction.push_back(junction_id(next));
                        plan.exit_cost.push_back(cost);
                        break;
                    }
                    const std::int32_t after = nb[2 * next] == prev ? nb[2 * next + 1] : nb[2 * next];
                    prev = next;
                    next = after;
                }
            }
        }
        plan.exit_begin.push_back(static_cast<std::int64_t>(plan.exit_junction.size()));
        plan.direct_begin.push_back(static_cast<std::int64_t>(plan.direct_node.size()));
        // Long chains make the walks themselves expensive; bail out early.
        if (plan.direct_node.size() > static_cast<std::size_t>(4 * n + 64 * (i + 1))) return ChainPlan{};
    }
    plan.use = 2 * static_cast<std::int64_t>(plan.junctions.size()) <= n_sources;
    if (!plan.use) return ChainPlan{};
    return plan;
}

}  // namespace warehouse::detail
