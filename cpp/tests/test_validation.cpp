// Every entry point rejects malformed input with std::invalid_argument.
#include <cmath>
#include <limits>

#include "check.hpp"

int main() {
    // A valid 3-node path graph 0 -> 1 -> 2.
    std::vector<std::int32_t> indptr{0, 1, 2, 2}, indices{1, 2};
    std::vector<double> lengths{1.0, 1.0};
    auto graph = [&] {
        return warehouse::CsrGraph{indptr.data(), indices.data(), lengths.data(),
                                   static_cast<std::int64_t>(indptr.size()) - 1,
                                   static_cast<std::int64_t>(indices.size())};
    };
    std::vector<std::int32_t> ids{0, 1};
    auto dm = [&] { warehouse::distance_matrix(graph(), ids.data(), 2, ids.data(), 2, 0); };
    auto sp = [&] { warehouse::shortest_paths(graph(), ids.data(), ids.data(), 2, nullptr, 0); };
    CHECK(!check::rejects(dm));
    CHECK(!check::rejects(sp));

    indptr = {1, 1, 2, 2};  // indptr[0] != 0
    CHECK(check::rejects(dm) && check::rejects(sp));
    indptr = {0, 2, 1, 2};  // decreasing
    CHECK(check::rejects(dm) && check::rejects(sp));
    indptr = {0, 1, 2, 3};  // last != m
    CHECK(check::rejects(dm) && check::rejects(sp));
    indptr = {0, 1, 2, 2};
    indices = {1, 3};  // out of range
    CHECK(check::rejects(dm) && check::rejects(sp));
    indices = {-1, 2};
    CHECK(check::rejects(dm) && check::rejects(sp));
    indices = {1, 2};
    lengths = {1.0, -0.5};  // negative
    CHECK(check::rejects(dm) && check::rejects(sp));
    lengths = {1.0, std::nan("")};
    CHECK(check::rejects(dm) && check::rejects(sp));
    lengths = {1.0, std::numeric_limits<double>::infinity()};
    CHECK(check::rejects(dm) && check::rejects(sp));
    lengths = {1.0, 1.0};
    ids = {0, 3};  // source/start out of range
    CHECK(check::rejects(dm) && check::rejects(sp));
    ids = {0, -2};
    CHECK(check::rejects(dm) && check::rejects(sp));
    ids = {0, 1};
    CHECK(check::rejects([&] { warehouse::distance_matrix(graph(), ids.data(), 2, ids.data(), 2, -1); }));
    CHECK(check::rejects([&] { warehouse::shortest_paths(graph(), ids.data(), ids.data(), 2, nullptr, -3); }));
    CHECK(check::rejects([&] { warehouse::distance_matrix(graph(), ids.data(), -1, ids.data(), 2, 0); }));

    // Grids: cells outside the grid, negative shapes.
    std::vector<std::uint8_t> grid(6, 1);
    std::vector<std::int32_t> ok{0, 0}, bad_row{2, 0}, bad_col{0, -1};
    auto gp = [&](const std::vector<std::int32_t>& s, const std::vector<std::int32_t>& t, std::int64_t rows) {
        return [&, rows] { warehouse::grid_paths(grid.data(), rows, 3, s.data(), t.data(), 1, true, true); };
    };
    CHECK(!check::rejects(gp(ok, ok, 2)));
    CHECK(check::rejects(gp(bad_row, ok, 2)));
    CHECK(check::rejects(gp(ok, bad_col, 2)));
    CHECK(check::rejects(gp(ok, ok, -2)));
    // Messages name the argument.
    try {
        ids = {0, 7};
        dm();
    } catch (const std::invalid_argument& e) {
        CHECK(std::string(e.what()).find("sources[1]") != std::string::npos);
    }
    return check::report("test_validation");
}
