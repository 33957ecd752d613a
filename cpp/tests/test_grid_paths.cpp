// grid_paths: validity and optimality of every flavour on random grids, plus
// hand-made cases for the turn penalty and for first-reached-wins.
#include <cstdlib>
#include <deque>
#include <limits>

#include "check.hpp"

namespace {

struct Case {
    int rows, cols;
    std::vector<std::uint8_t> passable;
};

using Path = std::vector<std::int32_t>;

std::vector<Path> run(const Case& c, const std::vector<std::int32_t>& st, const std::vector<std::int32_t>& go,
                      bool turn_penalty, bool first_reached) {
    const auto b = warehouse::grid_paths(c.passable.data(), c.rows, c.cols, st.data(), go.data(), st.size() / 2,
                                         turn_penalty, first_reached);
    std::vector<Path> out;
    for (std::size_t i = 0; i + 1 < b.offsets.size(); ++i)
        out.emplace_back(b.nodes.begin() + b.offsets[i], b.nodes.begin() + b.offsets[i + 1]);
    return out;
}

int turns(const Path& p, int cols) {
    int n = 0;
    for (std::size_t i = 2; i < p.size(); ++i) n += (p[i] - p[i - 1]) != (p[i - 1] - p[i - 2]);
    (void)cols;
    return n;
}

// A 4-connected walk from s to t that only enters passable cells (s, t exempt).
bool valid(const Case& c, const Path& p, int s, int t) {
    if (p.empty() || p.front() != s || p.back() != t) return false;
    for (std::size_t i = 1; i < p.size(); ++i) {
        const int a = p[i - 1], b = p[i];
        const int dr = std::abs(a / c.cols - b / c.cols), dc = std::abs(a % c.cols - b % c.cols);
        if (dr + dc != 1) return false;
        if (!c.passable[b] && b != t && b != s) return false;
    }
    return true;
}

// Reference: BFS hop distance, and optimal moves+turns by Dijkstra over (cell, heading).
int bfs_hops(const Case& c, int s, int t) {
    std::vector<int> d(c.rows * c.cols, -1);
    std::deque<int> q{s};
    d[s] = 0;
    while (!q.empty()) {
        const int v = q.front();
        q.pop_front();
        const int r = v / c.cols, col = v % c.cols;
        const int nb[4] = {r > 0 ? v - c.cols : -1, col > 0 ? v - 1 : -1, col + 1 < c.cols ? v + 1 : -1,
                           r + 1 < c.rows ? v + c.cols : -1};
        for (int u : nb)
            if (u >= 0 && d[u] < 0 && (c.passable[u] || u == t)) d[u] = d[v] + 1, q.push_back(u);
    }
    return d[t];
}

int turn_cost_opt(const Case& c, int s, int t) {
    const int cells = c.rows * c.cols, inf = std::numeric_limits<int>::max();
    std::vector<int> d(cells * 5, inf);
    std::vector<char> done(cells * 5, 0);
    d[s * 5 + 4] = 0;
    const int dr[4] = {-1, 0, 0, 1}, dc[4] = {0, -1, 1, 0};
    for (;;) {
        int v = -1;
        for (int x = 0; x < cells * 5; ++x)
            if (!done[x] && d[x] < inf && (v < 0 || d[x] < d[v])) v = x;
        if (v < 0) return -1;
        done[v] = 1;
        const int cell = v / 5, h = v % 5;
        if (cell == t) return d[v];
        for (int k = 0; k < 4; ++k) {
            const int nr = cell / c.cols + dr[k], nc = cell % c.cols + dc[k];
            if (nr < 0 || nr >= c.rows || nc < 0 || nc >= c.cols) continue;
            const int u = nr * c.cols + nc;
            if (!c.passable[u] && u != t && u != s) continue;
            const int w = 1 + (h != 4 && h != k);
            if (d[v] + w < d[u * 5 + k]) d[u * 5 + k] = d[v] + w;
        }
    }
}

}  // namespace

int main() {
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> u01(0, 1);
    for (int trial = 0; trial < 80; ++trial) {
        Case c{2 + trial % 9, 2 + (trial * 7) % 11, {}};
        c.passable.resize(c.rows * c.cols);
        for (auto& p : c.passable) p = u01(rng) > 0.3;
        std::uniform_int_distribution<int> row(0, c.rows - 1), col(0, c.cols - 1);
        std::vector<std::int32_t> st, go;
        for (int i = 0; i < 25; ++i) st.push_back(row(rng)), st.push_back(col(rng)), go.push_back(row(rng)), go.push_back(col(rng));
        const auto plain = run(c, st, go, false, false);
        const auto first = run(c, st, go, false, true);
        const auto turn_opt = run(c, st, go, true, false);
        const auto turn_first = run(c, st, go, true, true);
        bool ok = true;
        for (int i = 0; i < 25; ++i) {
            const int s = st[2 * i] * c.cols + st[2 * i + 1], t = go[2 * i] * c.cols + go[2 * i + 1];
            const int hops = bfs_hops(c, s, t);
            if (hops < 0) {
                ok = ok && plain[i].empty() && first[i].empty() && turn_opt[i].empty() && turn_first[i].empty();
                continue;
            }
            ok = ok && valid(c, plain[i], s, t) && valid(c, first[i], s, t) && valid(c, turn_opt[i], s, t) &&
                 valid(c, turn_first[i], s, t);
            ok = ok && static_cast<int>(plain[i].size()) == hops + 1;  // optimal
            ok = ok && static_cast<int>(first[i].size()) >= hops + 1;
            const int best = turn_cost_opt(c, s, t);
            const auto cost = [&](const Path& p) { return static_cast<int>(p.size()) - 1 + turns(p, c.cols); };
            ok = ok && cost(turn_opt[i]) == best && cost(turn_first[i]) >= best;
        }
        CHECK(ok);
    }

    // Open 5 x 5 grid, corner to corner: plain A* (TA-RWARE) zig-zags, the
    // turn-penalised search takes a single turn.
    {
        Case c{5, 5, std::vector<std::uint8_t>(25, 1)};
        const std::vector<std::int32_t> st{0, 0}, go{4, 4};
        const Path plain = run(c, st, go, false, false)[0];
        const Path turned = run(c, st, go, true, false)[0];
        const Path turned_first = run(c, st, go, true, true)[0];
        CHECK(plain.size() == 9 && turned.size() == 9 && turned_first.size() == 9);
        CHECK(turns(turned, 5) == 1 && turns(turned_first, 5) == 1);
        CHECK(turns(plain, 5) > 1);
    }

    // First-reached-wins is not optimal. Grid (start S on a blocked cell, which
    // is allowed; G the goal):
    //   # G
    //   . .
    //   S .
    // Up is tried before right, so (1,1) is first reached via (1,0): up, right,
    // up = 3 moves + 2 turns. The optimum is right, up, up = 3 moves + 1 turn.
    {
        Case c{3, 2, {0, 1, 1, 1, 0, 1}};
        const std::vector<std::int32_t> st{2, 0}, go{0, 1};
        CHECK((run(c, st, go, true, true)[0] == Path{4, 2, 3, 1}));
        CHECK((run(c, st, go, true, false)[0] == Path{4, 5, 3, 1}));
        CHECK((run(c, st, go, false, false)[0] == Path{4, 2, 3, 1}));  // plain: 2 turns, also 3 moves
    }

    // Golden paths from pyastar2d 1.1.4, the search TA-RWARE's Warehouse.find_path
    // calls (start kept): plain mode must match them cell for cell, tie-breaking included.
    {
        const char* rows[7] = {".#...###.#", "..#.#.....", "#...#....#", ".........#",
                               "##......##", "........#.", "....#...##"};
        Case c{7, 10, {}};
        for (const char* r : rows)
            for (int k = 0; k < 10; ++k) c.passable.push_back(r[k] != '#');
        const std::vector<std::int32_t> st{6, 0, 0, 3, 0, 8, 0, 7, 4, 5, 5, 8, 2, 4, 1, 2, 2, 1, 2, 1, 2, 2, 5, 5};
        const std::vector<std::int32_t> go{4, 0, 1, 4, 3, 0, 2, 4, 4, 1, 3, 3, 5, 5, 1, 4, 4, 7, 2, 2, 0, 1, 3, 1};
        const std::vector<Path> expected{{60, 50, 40},
                                         {3, 4, 14},
                                         {8, 18, 17, 16, 15, 25, 35, 34, 33, 32, 31, 30},
                                         {7, 17, 16, 15, 25, 24},
                                         {45, 44, 43, 42, 41},
                                         {58, 57, 47, 37, 36, 35, 34, 33},
                                         {24, 25, 35, 45, 55},
                                         {12, 13, 14},
                                         {21, 22, 23, 33, 43, 44, 45, 46, 47},
                                         {21, 22},
                                         {22, 21, 11, 1},
                                         {55, 45, 35, 34, 33, 32, 31}};
        CHECK(run(c, st, go, false, false) == expected);
    }

    // Start == goal, walled-off goal, blocked goal cell (always passable).
    {
        Case c{3, 3, {1, 0, 1, 1, 0, 1, 1, 0, 0}};
        const std::vector<std::int32_t> st{0, 0, 0, 0, 0, 0}, go{0, 0, 0, 2, 2, 2};
        for (bool tp : {false, true})
            for (bool fr : {false, true}) {
                const auto p = run(c, st, go, tp, fr);
                CHECK((p[0] == Path{0}));
                CHECK(p[1].empty());
                CHECK(p[2].empty());
            }
        c.passable[7] = 1;  // open (2,1): the blocked goal (2,2) becomes reachable
        for (bool tp : {false, true}) CHECK((run(c, {0, 0}, {2, 2}, tp, false)[0] == Path{0, 3, 6, 7, 8}));
    }
    return check::report("test_grid_paths");
}
