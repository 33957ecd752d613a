#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "warehouse/routing.hpp"

namespace warehouse {

void validate_csr(const CsrGraph& g) {
    using std::to_string;
    if (g.n < 0 || g.m < 0) throw std::invalid_argument("graph sizes must be non-negative");
    if (g.n >= std::numeric_limits<std::int32_t>::max())
        throw std::invalid_argument("too many nodes for int32 ids: " + to_string(g.n));
    if (g.m > std::numeric_limits<std::int32_t>::max())
        throw std::invalid_argument("too many edges for int32 indptr: " + to_string(g.m));
    if (g.indptr == nullptr) throw std::invalid_argument("indptr is missing");
    if (g.m > 0 && (g.indices == nullptr || g.lengths == nullptr))
        throw std::invalid_argument("indices/lengths are missing");
    if (g.indptr[0] != 0) throw std::invalid_argument("indptr[0] must be 0, got " + to_string(g.indptr[0]));
    for (std::int64_t v = 0; v < g.n; ++v) {
        if (g.indptr[v + 1] < g.indptr[v])
            throw std::invalid_argument("indptr must be non-decreasing: indptr[" + to_string(v + 1) +
                                        "] = " + to_string(g.indptr[v + 1]) + " < indptr[" + to_string(v) +
                                        "] = " + to_string(g.indptr[v]));
    }
    if (g.indptr[g.n] != g.m)
        throw std::invalid_argument("indptr[-1] = " + to_string(g.indptr[g.n]) +
                                    " must equal the number of edges len(indices) = " + to_string(g.m));
    for (std::int64_t e = 0; e < g.m; ++e) {
        const std::int32_t u = g.indices[e];
        if (u < 0 || u >= g.n)
            throw std::invalid_argument("indices[" + to_string(e) + "] = " + to_string(u) +
                                        " is out of range [0, " + to_string(g.n) + ")");
        const double len = g.lengths[e];
        if (!(len >= 0.0) || !std::isfinite(len))
            throw std::invalid_argument("lengths[" + to_string(e) + "] = " + std::to_string(len) +
                                        " must be finite and >= 0");
    }
}

}  // namespace warehouse
