// The order draws without Python, on a scripted bit generator: Lemire's rejection, distinct samples from
// both of numpy's uniform branches, weights that exclude items, sorted orders, bad input. (Equality with
// numpy's Generator.choice, numbers and state, is tested from pytest: tests/test_ptg_order_draws.py.)
#include <algorithm>
#include <cstdint>
#include <set>
#include <vector>

#include "check.hpp"
#include "warehouse/order_draws.hpp"

using warehouse::BitGen;

namespace {

// Plays back `script` as 32-bit draws (then a splitmix64 stream), counting the draws taken.
struct Scripted {
    std::vector<std::uint32_t> script;
    std::size_t next = 0;
    std::uint64_t mix = 0x9E3779B97F4A7C15ull;
    std::uint64_t u64() {
        std::uint64_t z = (mix += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    std::uint32_t u32() { return next < script.size() ? script[next++] : (++next, static_cast<std::uint32_t>(u64() >> 32)); }
};

BitGen bits_of(Scripted& s) {
    BitGen b{};
    b.state = &s;
    b.next_uint64 = [](void* st) { return static_cast<Scripted*>(st)->u64(); };
    b.next_uint32 = [](void* st) { return static_cast<Scripted*>(st)->u32(); };
    b.next_double = [](void* st) { return static_cast<double>(static_cast<Scripted*>(st)->u64() >> 11) * 0x1.0p-53; };
    b.next_raw = b.next_uint64;
    return b;
}

bool distinct_in_range(const std::vector<std::int64_t>& v, std::int64_t population) {
    std::set<std::int64_t> seen(v.begin(), v.end());
    return seen.size() == v.size() && *seen.begin() >= 0 && *seen.rbegin() < population;
}

}  // namespace

int main() {
    {   // a one-value range takes no draw; a draw in the biased low part is rejected and drawn again
        Scripted s{{0u, 0xFFFFFFFFu}};
        BitGen b = bits_of(s);
        CHECK(warehouse::bounded_uint32(b, 0) == 0 && s.next == 0);
        const std::uint32_t max = 0x80000000u;   // span 2^31 + 1: threshold 2^31 - 1, so a draw of 0 is biased
        const std::uint32_t v = warehouse::bounded_uint32(b, max);
        CHECK(s.next == 2);
        CHECK(v == static_cast<std::uint32_t>((std::uint64_t{0xFFFFFFFFu} * (std::uint64_t{max} + 1)) >> 32));
        Scripted t{{0x40000001u}};   // just past 1/4 of the way up: accepted, one draw
        BitGen c = bits_of(t);
        CHECK(warehouse::bounded_uint32(c, 99) == 25 && t.next == 1);
        CHECK(check::rejects([&] { warehouse::bounded_uint32(c, 0xFFFFFFFFu); }));
    }
    {   // Floyd's branch and the partial shuffle of a large population: distinct items in range
        Scripted s;
        BitGen b = bits_of(s);
        for (auto [population, size] : std::vector<std::pair<std::int64_t, std::int64_t>>{
                 {1, 1}, {9, 9}, {60, 40}, {500, 100}, {20000, 1000}, {20000, 20000}}) {
            std::vector<std::int64_t> out(static_cast<std::size_t>(size));
            warehouse::choose_uniform(b, population, size, out.data());
            CHECK(distinct_in_range(out, population));
        }
        std::vector<std::int64_t> out(3);
        CHECK(check::rejects([&] { warehouse::choose_uniform(b, 2, 3, out.data()); }));
        CHECK(check::rejects([&] { warehouse::choose_uniform(b, -1, 0, out.data()); }));
    }
    {   // weights: zero-weight items are never drawn; all the others when asked for as many
        Scripted s;
        BitGen b = bits_of(s);
        const std::vector<double> p = {0.0, 0.5, 0.0, 0.3, 0.15, 0.0, 0.05};
        std::vector<std::int64_t> out(4);
        warehouse::choose_weighted(b, p.data(), 7, 4, out.data());
        std::sort(out.begin(), out.end());
        CHECK((out == std::vector<std::int64_t>{1, 3, 4, 6}));
        for (int rep = 0; rep < 50; ++rep) {
            std::vector<std::int64_t> two(2);
            warehouse::choose_weighted(b, p.data(), 7, 2, two.data());
            CHECK(distinct_in_range(two, 7) && p[static_cast<std::size_t>(two[0])] > 0 && p[static_cast<std::size_t>(two[1])] > 0);
        }
        std::vector<std::int64_t> five(5);
        CHECK(check::rejects([&] { warehouse::choose_weighted(b, p.data(), 7, 5, five.data()); }));
        const std::vector<double> negative = {0.6, -0.1, 0.5};
        CHECK(check::rejects([&] { warehouse::choose_weighted(b, negative.data(), 3, 1, five.data()); }));
    }
    {   // orders: their own sizes, sorted, distinct, shifted past the delivery locations
        Scripted s;
        BitGen b = bits_of(s);
        const std::vector<std::int64_t> counts = {3, 1, 5, 2};
        const auto draw = warehouse::draw_order_locations(b, counts.data(), 4, nullptr, 12, 2);
        CHECK((draw.offsets == std::vector<std::int64_t>{0, 3, 4, 9, 11}));
        CHECK(draw.locations.size() == 11);
        for (std::size_t i = 0; i + 1 < draw.offsets.size(); ++i) {
            const auto* first = draw.locations.data() + draw.offsets[i];
            const auto* last = draw.locations.data() + draw.offsets[i + 1];
            CHECK(std::adjacent_find(first, last, [](int a, int c) { return a >= c; }) == last);   // strictly sorted
            CHECK(*first >= 2 && *(last - 1) < 14);
        }
        const std::vector<std::int64_t> bad = {2, -1};
        CHECK(check::rejects([&] { warehouse::draw_order_locations(b, bad.data(), 2, nullptr, 12, 2); }));
    }
    return check::report("test_order_draws");
}
