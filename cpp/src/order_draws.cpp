// numpy's Generator.choice(replace=False), call for call on its bit generator (see order_draws.hpp).
#include "warehouse/order_draws.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unordered_set>

namespace warehouse {

std::uint32_t bounded_uint32(BitGen& bits, std::uint32_t max) {
    if (max == 0) return 0;   // numpy draws nothing for a one-value range
    if (max == 0xFFFFFFFFu) throw std::invalid_argument("bounded_uint32: a range of 2^32 values is not supported");
    const std::uint32_t span = max + 1;
    std::uint64_t m = static_cast<std::uint64_t>(bits.next_uint32(bits.state)) * span;
    std::uint32_t low = static_cast<std::uint32_t>(m);
    if (low < span) {   // only then can the draw fall in the biased part; the bound is cheap to test first
        const std::uint32_t threshold = (0xFFFFFFFFu - max) % span;
        while (low < threshold) {
            m = static_cast<std::uint64_t>(bits.next_uint32(bits.state)) * span;
            low = static_cast<std::uint32_t>(m);
        }
    }
    return static_cast<std::uint32_t>(m >> 32);
}

namespace {

constexpr std::int64_t kMaxPopulation = 0x7FFFFFFF;

void check_sizes(const char* what, std::int64_t population, std::int64_t size) {
    if (population < 0 || population > kMaxPopulation)
        throw std::invalid_argument(std::string(what) + ": population " + std::to_string(population) +
                                    " is outside [0, 2^31 - 1]");
    if (size < 0 || size > population)
        throw std::invalid_argument(std::string(what) + ": cannot take " + std::to_string(size) +
                                    " distinct items from " + std::to_string(population));
}

// numpy's _shuffle_int: swaps data[i] with a uniform data[j], j <= i, for i = n-1 down to `first`
void shuffle_down_to(BitGen& bits, std::int64_t n, std::int64_t first, std::int64_t* data) {
    for (std::int64_t i = n - 1; i >= first; --i) {
        const std::int64_t j = bounded_uint32(bits, static_cast<std::uint32_t>(i));
        std::swap(data[i], data[j]);
    }
}

}  // namespace

void choose_uniform(BitGen& bits, std::int64_t population, std::int64_t size, std::int64_t* out) {
    check_sizes("choose_uniform", population, size);
    if (population > 10000 && size > population / 50) {   // numpy's cut-off for shuffle=True
        std::vector<std::int64_t> all(static_cast<std::size_t>(population));
        for (std::int64_t i = 0; i < population; ++i) all[static_cast<std::size_t>(i)] = i;
        shuffle_down_to(bits, population, std::max<std::int64_t>(population - size, 1), all.data());
        std::copy(all.end() - size, all.end(), out);
        return;
    }
    // Floyd's algorithm: for j = population - size .. population - 1, take a uniform value in [0, j],
    // or j itself when that value is taken already. Orders hold few lines: a linear scan is the set then.
    std::unordered_set<std::int64_t> seen;
    const bool scan = size <= 64;
    for (std::int64_t j = population - size, k = 0; j < population; ++j, ++k) {
        const std::int64_t value = bounded_uint32(bits, static_cast<std::uint32_t>(j));
        const bool fresh = scan ? std::find(out, out + k, value) == out + k : seen.count(value) == 0;
        out[k] = fresh ? value : j;
        if (!scan) seen.insert(out[k]);
    }
    shuffle_down_to(bits, size, 1, out);
}

void choose_weighted(BitGen& bits, const double* p, std::int64_t population, std::int64_t size,
                     std::int64_t* out) {
    check_sizes("choose_weighted", population, size);
    const auto n = static_cast<std::size_t>(population);
    std::vector<double> left(p, p + n), cdf(n), x;
    if (!std::all_of(p, p + n, [](double w) { return std::isfinite(w) && w >= 0.0; }))
        throw std::invalid_argument("choose_weighted: probabilities must be finite and >= 0");
    if (std::count_if(p, p + n, [](double w) { return w > 0.0; }) < size)
        throw std::invalid_argument("choose_weighted: fewer items with probability > 0 than asked for");
    std::vector<char> taken(n, 0);
    std::int64_t found = 0;
    while (found < size) {
        x.resize(static_cast<std::size_t>(size - found));
        for (double& u : x) u = bits.next_double(bits.state);
        for (std::int64_t k = 0; k < found; ++k) left[static_cast<std::size_t>(out[k])] = 0.0;
        double sum = 0.0;   // np.cumsum: a running sum, left to right
        for (std::size_t i = 0; i < n; ++i) cdf[i] = sum += left[i];
        const double last = cdf[n - 1];
        if (!(last > 0.0)) throw std::invalid_argument("choose_weighted: fewer items with probability > 0 than asked for");
        for (double& c : cdf) c /= last;
        for (double u : x) {   // searchsorted(side='right'), then the new values in the order first drawn
            const auto i = static_cast<std::size_t>(std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin());
            if (i >= n) throw std::invalid_argument("choose_weighted: a draw fell past the cdf (probabilities are not finite)");
            if (taken[i] == 0) {   // else taken by an earlier draw (a zeroed item is never drawn)
                taken[i] = 1;
                out[found++] = static_cast<std::int64_t>(i);
            }
        }
    }
}

OrderLocations draw_order_locations(BitGen& bits, const std::int64_t* counts, std::int64_t n_orders,
                                    const double* weights, std::int64_t n_items, std::int32_t offset) {
    OrderLocations draw;
    draw.offsets.assign(static_cast<std::size_t>(n_orders) + 1, 0);
    for (std::int64_t i = 0; i < n_orders; ++i) {
        if (counts[i] < 0) throw std::invalid_argument("draw_order_locations: a negative line count");
        if (counts[i] > n_items)   // more lines than items cannot be drawn without replacement; the sum then overflowed
            throw std::invalid_argument("draw_order_locations: an order of more lines than items");
        draw.offsets[static_cast<std::size_t>(i) + 1] = draw.offsets[static_cast<std::size_t>(i)] + counts[i];
    }
    draw.locations.resize(static_cast<std::size_t>(draw.offsets.back()));
    std::vector<std::int64_t> pick;
    for (std::int64_t i = 0; i < n_orders; ++i) {
        pick.resize(static_cast<std::size_t>(counts[i]));
        if (weights == nullptr) choose_uniform(bits, n_items, counts[i], pick.data());
        else choose_weighted(bits, weights, n_items, counts[i], pick.data());
        std::sort(pick.begin(), pick.end());
        auto* dst = draw.locations.data() + draw.offsets[static_cast<std::size_t>(i)];
        for (std::size_t k = 0; k < pick.size(); ++k) dst[k] = static_cast<std::int32_t>(pick[k]) + offset;
    }
    return draw;
}

}  // namespace warehouse
