#include "junction_matrix.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "parallel.hpp"

namespace warehouse::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int32_t kNone = -1;
constexpr std::int64_t kMinSources = 32;

// Per call. (A thread_local one reused between calls measured no faster here and,
// by keeping its blocks on the heap, slowed the plain searches of graphs this
// path declines by 2-4%.)
struct Scratch {
    std::vector<std::int32_t> nb;         // [2n] undirected neighbours of chain nodes
    std::vector<std::int32_t> junction;   // [n] junction index, or kNone for chain nodes
    std::vector<std::int32_t> junctions;  // junction index -> node
    // Chain nodes, per node: chain index and, from end A, the sums of forward
    // (towards B) and backward (towards A) edge lengths up to the node (pos:
    // 1, 2, ... from A), missing
    // one-way edges counted in bf / bb instead.
    std::vector<std::int32_t> chain, pos, bf, bb;
    std::vector<double> pf, pb;
    // Per chain: end junction indices, and the same sums up to end B.
    std::vector<std::int32_t> chain_a, chain_b, end_bf, end_bb;
    std::vector<double> end_pf, end_pb;
    std::vector<double> dist;  // [J, J] junction-to-junction distances
    std::vector<double> from;  // [J, n_targets] X(J, t)
    // Per target slot: entry junctions and the walks from them.
    std::vector<std::int32_t> ta, tb;
    std::vector<double> ea, eb;
    // Target slots grouped by chain (for the along-chain walks).
    std::vector<std::int32_t> slot_begin, slots;
};

// row = min(ca + xa, cb + xb) * scale, elementwise; kept apart (restrict, plain
// select) so that it vectorises.
void exits_row(const double* __restrict xa, double ca, const double* __restrict xb, double cb, double scale,
               std::int64_t n, double* __restrict row) {
    if (scale == 1.0) {
        for (std::int64_t j = 0; j < n; ++j) {
            const double a = ca + xa[j], b = cb + xb[j];
            row[j] = b < a ? b : a;
        }
    } else {
        for (std::int64_t j = 0; j < n; ++j) {
            const double a = ca + xa[j], b = cb + xb[j];
            row[j] = (b < a ? b : a) * scale;
        }
    }
}

// Floyd-Warshall step: di = min(di, dik + dk), di and dk distinct rows.
void relax_row(double* __restrict di, double dik, const double* __restrict dk, std::int64_t n) {
    for (std::int64_t j = 0; j < n; ++j) {
        const double via = dik + dk[j];
        di[j] = via < di[j] ? via : di[j];
    }
}

void scaled_row(const double* __restrict x, double scale, std::int64_t n, double* __restrict row) {
    for (std::int64_t j = 0; j < n; ++j) row[j] = x[j] * scale;
}


}  // namespace

bool junction_matrix(const CsrGraph& g, const LengthModel& lm, const std::int32_t* sources, std::int64_t n_sources,
                     const std::int32_t* targets, std::int64_t n_targets, int threads, double* out) {
    if (n_sources < kMinSources || n_targets == 0) return false;
    const std::int32_t n = static_cast<std::int32_t>(g.n);
    Scratch S;

    // Undirected neighbourhoods: up to two distinct other nodes, else junction.
    auto& nb = S.nb;
    auto& junction = S.junction;
    nb.assign(2 * static_cast<std::size_t>(n), kNone);
    junction.assign(n, kNone);
    constexpr std::int32_t kMany = -2;  // marker while counting: junction
    std::int64_t many = 0;              // nodes marked so far: a lower bound on the junctions
    auto add = [&](std::int32_t v, std::int32_t u) {
        if (junction[v] == kMany) return;
        std::int32_t* s = &nb[2 * static_cast<std::size_t>(v)];
        if (u == v) junction[v] = kMany, ++many;  // self-loop
        else if (s[0] == u || s[1] == u) return;
        else if (s[0] == kNone) s[0] = u;
        else if (s[1] == kNone) s[1] = u;
        else junction[v] = kMany, ++many;
    };
    for (std::int32_t v = 0; v < n; ++v) {
        for (std::int32_t e = g.indptr[v]; e < g.indptr[v + 1]; ++e) {
            add(v, g.indices[e]);
            add(g.indices[e], v);
        }
        if (2 * many > n_sources) return false;  // grids, open floors: give up early
    }
    auto& junctions = S.junctions;
    junctions.clear();
    for (std::int32_t v = 0; v < n; ++v) {
        if (junction[v] == kMany || nb[2 * static_cast<std::size_t>(v) + 1] == kNone) {
            junction[v] = static_cast<std::int32_t>(junctions.size());
            junctions.push_back(v);
        }
    }
    if (2 * static_cast<std::int64_t>(junctions.size()) > n_sources) return false;

    // Edge weights: hop counts (BFS) or integer lengths (Dial) as doubles, so
    // every sum below is exact; scaled by `unit` at the end.
    const double unit = lm.kind != SearchKind::Heap ? lm.unit : 1.0;
    auto weight = [&](std::int32_t e) {
        switch (lm.kind) {
            case SearchKind::Bfs: return 1.0;
            case SearchKind::Dial: return static_cast<double>(lm.w[e]);
            default: return g.lengths[e];
        }
    };
    auto edge = [&](std::int32_t v, std::int32_t u) {  // shortest edge v -> u, +inf if none
        double best = kInf;
        for (std::int32_t e = g.indptr[v]; e < g.indptr[v + 1]; ++e)
            if (g.indices[e] == u) best = std::min(best, weight(e));
        return best;
    };

    // Chains: walk from end junction A through `first` until the next junction.
    auto& chain = S.chain;
    auto& pos = S.pos;
    auto &bf = S.bf, &bb = S.bb;
    auto &pf = S.pf, &pb = S.pb;
    chain.assign(n, kNone);
    pos.resize(n);
    bf.resize(n);
    bb.resize(n);
    pf.resize(n);
    pb.resize(n);
    S.chain_a.clear();
    S.chain_b.clear();
    S.end_bf.clear();
    S.end_bb.clear();
    S.end_pf.clear();
    S.end_pb.clear();
    auto walk = [&](std::int32_t a, std::int32_t first) {
        const auto c = static_cast<std::int32_t>(S.chain_a.size());
        S.chain_a.push_back(junction[a]);
        std::int32_t prev = a, cur = first, nf = 0, nbk = 0, at = 0;
        double sf = 0.0, sb = 0.0;
        for (;;) {
            const double lf = edge(prev, cur), lb = edge(cur, prev);
            if (lf == kInf) ++nf; else sf += lf;
            if (lb == kInf) ++nbk; else sb += lb;
            if (junction[cur] != kNone) break;
            chain[cur] = c;
            pos[cur] = ++at;
            bf[cur] = nf;
            bb[cur] = nbk;
            pf[cur] = sf;
            pb[cur] = sb;
            const std::int32_t* s = &nb[2 * static_cast<std::size_t>(cur)];
            const std::int32_t next = s[0] == prev ? s[1] : s[0];
            prev = cur;
            cur = next;
        }
        S.chain_b.push_back(junction[cur]);
        S.end_bf.push_back(nf);
        S.end_bb.push_back(nbk);
        S.end_pf.push_back(sf);
        S.end_pb.push_back(sb);
    };
    for (std::int32_t v = 0; v < n; ++v) {
        if (junction[v] != kNone || chain[v] != kNone) continue;
        for (int d = 0; d < 2; ++d) {
            const std::int32_t u = nb[2 * static_cast<std::size_t>(v) + d];
            if (junction[u] != kNone) {
                walk(u, v);
                break;
            }
        }
    }
    for (std::int32_t v = 0; v < n; ++v) {  // left over: junction-free cycles
        if (junction[v] != kNone || chain[v] != kNone) continue;
        junction[v] = static_cast<std::int32_t>(junctions.size());
        junctions.push_back(v);
        walk(v, nb[2 * static_cast<std::size_t>(v)]);
    }
    const auto nj = static_cast<std::int64_t>(junctions.size());
    if (2 * nj > n_sources) return false;
    // Floyd-Warshall (~0.5 ns per inner step) against the plain searches it
    // replaces (cost model of search_rows in distance_matrix.cpp).
    const double factor = lm.kind == SearchKind::Bfs ? 1.0 : lm.kind == SearchKind::Dial ? 2.0 : 4.0;
    const double plain_ns = (5.0 * g.n + 2.0 * g.m) * factor * static_cast<double>(n_sources);
    if (0.5 * static_cast<double>(nj) * nj * nj > 0.5 * plain_ns) return false;

    // Junction-to-junction distances on the contracted graph.
    auto& D = S.dist;
    D.assign(static_cast<std::size_t>(nj * nj), kInf);
    for (std::int64_t i = 0; i < nj; ++i) {
        D[i * nj + i] = 0.0;
        const std::int32_t v = junctions[i];
        for (std::int32_t e = g.indptr[v]; e < g.indptr[v + 1]; ++e) {
            const std::int32_t j = junction[g.indices[e]];
            if (j != kNone) D[i * nj + j] = std::min(D[i * nj + j], weight(e));
        }
    }
    const auto n_chains = static_cast<std::int32_t>(S.chain_a.size());
    for (std::int32_t c = 0; c < n_chains; ++c) {
        const std::int64_t a = S.chain_a[c], b = S.chain_b[c];
        if (a == b) continue;
        if (S.end_bf[c] == 0) D[a * nj + b] = std::min(D[a * nj + b], S.end_pf[c]);
        if (S.end_bb[c] == 0) D[b * nj + a] = std::min(D[b * nj + a], S.end_pb[c]);
    }
    for (std::int64_t k = 0; k < nj; ++k) {
        const double* dk = D.data() + k * nj;
        for (std::int64_t i = 0; i < nj; ++i) {
            double* di = D.data() + i * nj;
            const double dik = di[k];
            if (dik == kInf || i == k) continue;  // row k itself cannot improve via k
            relax_row(di, dik, dk, nj);
        }
    }

    // Entries of every target slot, and X(J, t) = D(J, entry) + walk in.
    auto &ta = S.ta, &tb = S.tb;
    auto &ea = S.ea, &eb = S.eb;
    ta.resize(n_targets);
    tb.resize(n_targets);
    ea.resize(n_targets);
    eb.resize(n_targets);
    auto& slot_begin = S.slot_begin;
    slot_begin.assign(static_cast<std::size_t>(n_chains) + 1, 0);
    for (std::int64_t j = 0; j < n_targets; ++j) {
        const std::int32_t t = targets[j];
        if (junction[t] != kNone) {
            ta[j] = tb[j] = junction[t];
            ea[j] = 0.0;
            eb[j] = kInf;
        } else {
            const std::int32_t c = chain[t];
            ta[j] = S.chain_a[c];
            tb[j] = S.chain_b[c];
            ea[j] = bf[t] == 0 ? pf[t] : kInf;
            eb[j] = bb[t] == S.end_bb[c] ? S.end_pb[c] - pb[t] : kInf;
            ++slot_begin[c + 1];
        }
    }
    for (std::int32_t c = 0; c < n_chains; ++c) slot_begin[c + 1] += slot_begin[c];
    auto& slots = S.slots;
    slots.resize(slot_begin[n_chains]);
    {
        // slot_begin[c] is used as the fill cursor, then restored.
        for (std::int64_t j = 0; j < n_targets; ++j) {
            const std::int32_t t = targets[j];
            if (junction[t] == kNone) slots[slot_begin[chain[t]]++] = static_cast<std::int32_t>(j);
        }
        for (std::int32_t c = n_chains; c > 0; --c) slot_begin[c] = slot_begin[c - 1];
        slot_begin[0] = 0;
    }
    auto& X = S.from;
    X.resize(static_cast<std::size_t>(nj * n_targets));
    for (std::int64_t i = 0; i < nj; ++i) {
        const double* di = D.data() + i * nj;
        double* xi = X.data() + i * n_targets;
        for (std::int64_t j = 0; j < n_targets; ++j) xi[j] = std::min(di[ta[j]] + ea[j], di[tb[j]] + eb[j]);
    }

    // Rows: the better of the two exits, then walks along the source's own chain.
    // Scaling is fused in: min(a, b) * unit == min(a * unit, b * unit) for unit > 0
    // (rounding is monotone), so this stays bit-identical to scaling the minimum.
    const double scale = unit > 0.0 ? unit : 1.0;  // unit 0 (all lengths 0): fixed below
    const int workers = resolve_workers(threads, n_sources, 1.0 * static_cast<double>(n_sources) * n_targets);
    parallel_for(n_sources, workers, [&](std::int64_t i, int) {
        double* const row = out + i * n_targets;
        const std::int32_t s = sources[i];
        if (junction[s] != kNone) {
            const double* x = X.data() + junction[s] * n_targets;
            if (scale == 1.0) std::copy(x, x + n_targets, row);
            else scaled_row(x, scale, n_targets, row);
        } else {
            const std::int32_t c = chain[s];
            const double ca = bb[s] == 0 ? pb[s] : kInf;
            const double cb = bf[s] == S.end_bf[c] ? S.end_pf[c] - pf[s] : kInf;
            exits_row(X.data() + S.chain_a[c] * n_targets, ca, X.data() + S.chain_b[c] * n_targets, cb, scale,
                      n_targets, row);
            const std::int32_t ps = pos[s];
            for (std::int32_t q = slot_begin[c]; q < slot_begin[c + 1]; ++q) {
                const std::int32_t j = slots[q];
                const std::int32_t t = targets[j];
                double direct;
                if (pos[t] > ps) direct = bf[t] == bf[s] ? pf[t] - pf[s] : kInf;       // forward
                else if (pos[t] < ps) direct = bb[s] == bb[t] ? pb[s] - pb[t] : kInf;  // backward
                else direct = 0.0;                                                     // t == s
                row[j] = std::min(row[j], direct * scale);
            }
        }
        if (unit == 0.0)
            for (std::int64_t j = 0; j < n_targets; ++j) row[j] = row[j] == kInf ? kInf : 0.0;
    });
    return true;
}

}  // namespace warehouse::detail
