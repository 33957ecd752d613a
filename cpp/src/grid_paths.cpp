// 4-connected A* on a grid, in three flavours chosen by (turn_penalty, first_reached).
//
// What TA-RWARE does (uoe-agents/task-assignment-robotic-warehouse,
// tarware/warehouse.py, Warehouse.find_path): it builds a float32 weight grid with
// 1 on free cells and +inf on blocked ones (the goal and the start forced free)
// and calls pyastar2d.astar_path(weights, start, goal, allow_diagonal=False)
// (hjweide/pyastar2d, src/cpp/astar.cpp, astar()). That search:
//   - g(start) = 0, every other g = +inf; cost of a move = weight of the cell
//     entered (so 1 per move; blocked cells, cost +inf, are never entered);
//   - no turn cost at all, and it DOES re-relax: a neighbour is (re)pushed
//     whenever g(cur) + w < g(nbr) (strict), with priority g + Manhattan(nbr, goal)
//     as a float; there is no closed set, stale heap entries are simply expanded
//     again (a no-op, since their g is already final);
//   - neighbours in the order up (row-1), left (col-1), right (col+1), down (row+1);
//   - the open list is a std::priority_queue whose operator< compares only the
//     priority, so ties are broken by libstdc++'s binary-heap sift order;
//   - it stops when the goal is at the top of the queue and walks parents back.
//   TA-RWARE then drops the start cell from the returned path; we keep it
//   (contract: start and goal included).
// turn_penalty = false, first_reached = false reproduces that search exactly
// (same heap type, same comparator, same push sequence => same pops, given the
// same standard library: libstdc++, as in pyastar2d's Linux wheels). What TA-RWARE
// does around the call stays with the caller: which cells are free (other agents
// when care_for_agents, highways for pickers) and the picker's sideways start shift.
//
// The other flavours are ours (TA-RWARE has no turn cost):
//   turn_penalty: a move costs 1, plus 1 when its direction differs from the
//     previous move's (the first move from the start is free of turn cost).
//   first_reached: a cell's cost and parent are fixed the first time it is
//     generated; later, cheaper routes to it are ignored. Fast, not optimal.
//   turn_penalty && !first_reached: optimal A* over (cell, heading) states.
// Our flavours use Manhattan distance as heuristic, the same neighbour order,
// and break ties on priority by larger cost so far, then by push order.
#include <algorithm>
#include <cstdlib>
#include <functional>
#include <stdexcept>
#include <limits>
#include <queue>
#include <string>
#include <vector>

#include "warehouse/routing.hpp"

namespace warehouse {
namespace {

constexpr int kNoHeading = 4;
// Direction of the k-th neighbour: up, left, right, down.
constexpr int kDr[4] = {-1, 0, 0, 1};
constexpr int kDc[4] = {0, -1, 1, 0};

struct Grid {
    const std::uint8_t* passable;
    std::int32_t rows, cols;
};

// Per-search arrays with generation stamps, so a search costs only what it visits.
struct Stamps {
    std::vector<std::uint32_t> seen;
    std::uint32_t now = 0;
    void start(std::size_t size) {
        if (seen.size() != size) seen.assign(size, 0), now = 0;
        if (++now == 0) std::fill(seen.begin(), seen.end(), 0), now = 1;
    }
    bool fresh(std::size_t i) const { return seen[i] != now; }
    void mark(std::size_t i) { seen[i] = now; }
};

// --- exact pyastar2d replica ---------------------------------------------------
struct PyNode {
    std::int32_t idx;
    float cost;
};
struct PyNodeLess {  // pyastar2d's operator<: larger cost = lower priority
    bool operator()(const PyNode& a, const PyNode& b) const { return a.cost > b.cost; }
};

struct PyastarSearch {
    Stamps stamps;
    std::vector<float> cost;
    std::vector<std::int32_t> parent;

    void run(const Grid& g, std::int32_t start, std::int32_t goal, std::vector<std::int32_t>& out) {
        const std::size_t size = static_cast<std::size_t>(g.rows) * g.cols;
        if (cost.size() != size) cost.resize(size), parent.resize(size);
        stamps.start(size);
        const float inf = std::numeric_limits<float>::infinity();
        auto g_of = [&](std::int32_t i) { return stamps.fresh(i) ? inf : cost[i]; };
        stamps.mark(start);
        cost[start] = 0.0f;
        const std::int32_t goal_r = goal / g.cols, goal_c = goal % g.cols;
        std::priority_queue<PyNode, std::vector<PyNode>, PyNodeLess> open;
        open.push({start, 0.0f});
        bool found = false;
        while (!open.empty()) {
            const PyNode cur = open.top();
            if (cur.idx == goal) {
                found = true;
                break;
            }
            open.pop();
            const std::int32_t r = cur.idx / g.cols, c = cur.idx % g.cols;
            const std::int32_t nbrs[4] = {r > 0 ? cur.idx - g.cols : -1, c > 0 ? cur.idx - 1 : -1,
                                          c + 1 < g.cols ? cur.idx + 1 : -1,
                                          r + 1 < g.rows ? cur.idx + g.cols : -1};
            for (std::int32_t nb : nbrs) {
                if (nb < 0) continue;
                // Blocked cells weigh +inf: g + inf is never < anything.
                if (!g.passable[nb] && nb != goal && nb != start) continue;
                const float new_cost = cost[cur.idx] + 1.0f;
                if (new_cost < g_of(nb)) {
                    const float h = static_cast<float>(std::abs(nb / g.cols - goal_r) + std::abs(nb % g.cols - goal_c));
                    open.push({nb, new_cost + h});
                    stamps.mark(nb);
                    cost[nb] = new_cost;
                    parent[nb] = cur.idx;
                }
            }
        }
        if (!found) return;
        const std::size_t first = out.size();
        for (std::int32_t v = goal; v != start; v = parent[v]) out.push_back(v);
        out.push_back(start);
        std::reverse(out.begin() + first, out.end());
    }
};

// --- our flavours -------------------------------------------------------------
// Pop order: smallest f, then largest g (the deeper entry: on open floors this
// follows one path instead of flooding every tie), then first pushed.
struct OpenEntry {
    std::int64_t f, g;
    std::uint64_t seq;
    std::int32_t state;
    bool operator>(const OpenEntry& o) const {
        if (f != o.f) return f > o.f;
        if (g != o.g) return g < o.g;
        return seq > o.seq;
    }
};

struct TurnSearch {
    Stamps stamps;
    std::vector<std::int64_t> cost;
    std::vector<std::int32_t> parent;   // parent state
    std::vector<std::uint8_t> heading;  // first_reached: heading of the move into the cell
    std::vector<std::uint8_t> closed;

    // State = cell (first_reached) or cell * 5 + heading (optimal turn search; the
    // start state has heading kNoHeading).
    void run(const Grid& g, std::int32_t start, std::int32_t goal, int turn_cost, bool first_reached,
             std::vector<std::int32_t>& out) {
        const std::size_t cells = static_cast<std::size_t>(g.rows) * g.cols;
        const int per_cell = first_reached ? 1 : 5;
        const std::size_t size = cells * per_cell;
        if (cost.size() != size) cost.resize(size), parent.resize(size), heading.resize(size), closed.resize(size);
        stamps.start(size);
        const std::int32_t goal_r = goal / g.cols, goal_c = goal % g.cols;
        auto h_of = [&](std::int32_t cell) {
            return static_cast<std::int64_t>(std::abs(cell / g.cols - goal_r) + std::abs(cell % g.cols - goal_c));
        };
        auto touch = [&](std::int32_t s) {
            if (stamps.fresh(s)) {
                stamps.mark(s);
                cost[s] = std::numeric_limits<std::int64_t>::max();
                closed[s] = 0;
            }
        };
        std::priority_queue<OpenEntry, std::vector<OpenEntry>, std::greater<OpenEntry>> open;
        std::uint64_t seq = 0;
        const std::int32_t s0 = first_reached ? start : start * 5 + kNoHeading;
        touch(s0);
        cost[s0] = 0;
        parent[s0] = -1;
        heading[s0] = kNoHeading;
        open.push({h_of(start), 0, seq++, s0});
        std::int32_t reached = -1;
        while (!open.empty()) {
            const OpenEntry cur = open.top();
            open.pop();
            if (closed[cur.state]) continue;
            closed[cur.state] = 1;
            const std::int32_t cell = first_reached ? cur.state : cur.state / 5;
            if (cell == goal) {
                reached = cur.state;
                break;
            }
            const int head = first_reached ? heading[cur.state] : cur.state % 5;
            const std::int32_t r = cell / g.cols, c = cell % g.cols;
            for (int k = 0; k < 4; ++k) {
                const std::int32_t nr = r + kDr[k], nc = c + kDc[k];
                if (nr < 0 || nr >= g.rows || nc < 0 || nc >= g.cols) continue;
                const std::int32_t nb = nr * g.cols + nc;
                if (!g.passable[nb] && nb != goal && nb != start) continue;
                const std::int64_t step = 1 + ((head != kNoHeading && head != k) ? turn_cost : 0);
                const std::int64_t new_cost = cost[cur.state] + step;
                const std::int32_t ns = first_reached ? nb : nb * 5 + k;
                const bool is_new = stamps.fresh(ns);
                touch(ns);
                if (first_reached ? !is_new : !(new_cost < cost[ns])) continue;
                cost[ns] = new_cost;
                parent[ns] = cur.state;
                heading[ns] = static_cast<std::uint8_t>(k);
                open.push({new_cost + h_of(nb), new_cost, seq++, ns});
            }
        }
        if (reached < 0) return;
        const std::size_t first = out.size();
        for (std::int32_t s = reached; s >= 0; s = parent[s]) out.push_back(first_reached ? s : s / 5);
        std::reverse(out.begin() + first, out.end());
    }
};

void check_cells(const char* what, const std::int32_t* rc, std::int64_t count, const Grid& g) {
    for (std::int64_t i = 0; i < count; ++i) {
        const std::int32_t r = rc[2 * i], c = rc[2 * i + 1];
        if (r < 0 || r >= g.rows || c < 0 || c >= g.cols)
            throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "] = (" + std::to_string(r) +
                                        ", " + std::to_string(c) + ") is outside the " + std::to_string(g.rows) +
                                        " x " + std::to_string(g.cols) + " grid");
    }
}

}  // namespace

PathBatch grid_paths(const std::uint8_t* passable, std::int64_t rows, std::int64_t cols,
                     const std::int32_t* starts, const std::int32_t* goals, std::int64_t count,
                     bool turn_penalty, bool first_reached) {
    if (rows < 0 || cols < 0) throw std::invalid_argument("passable: negative grid shape");
    // The optimal turn search keeps 5 states per cell in int32 ids.
    if (rows * cols > std::numeric_limits<std::int32_t>::max() / 5)
        throw std::invalid_argument("passable: grid too large (" + std::to_string(rows) + " x " +
                                    std::to_string(cols) + ")");
    if (count < 0) throw std::invalid_argument("negative path count");
    if (rows * cols > 0 && passable == nullptr) throw std::invalid_argument("passable is missing");
    const Grid g{passable, static_cast<std::int32_t>(rows), static_cast<std::int32_t>(cols)};
    check_cells("starts", starts, count, g);
    check_cells("goals", goals, count, g);

    PathBatch batch;
    batch.offsets.assign(count + 1, 0);
    PyastarSearch pyastar;
    TurnSearch turns;
    for (std::int64_t i = 0; i < count; ++i) {
        const std::int32_t s = starts[2 * i] * g.cols + starts[2 * i + 1];
        const std::int32_t t = goals[2 * i] * g.cols + goals[2 * i + 1];
        if (!turn_penalty && !first_reached)
            pyastar.run(g, s, t, batch.nodes);
        else
            turns.run(g, s, t, turn_penalty ? 1 : 0, first_reached, batch.nodes);
        batch.offsets[i + 1] = static_cast<std::int64_t>(batch.nodes.size());
    }
    return batch;
}

}  // namespace warehouse
