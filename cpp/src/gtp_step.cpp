// GTP step kernel; mirrors warehouse/envs/gtp/dynamics.py phase for phase (read that
// file's docstring for the rules; comments here only mark where C++ differs in form).
#include "warehouse/gtp_step.hpp"

#include <algorithm>
#include <climits>
#include <limits>
#include <stdexcept>
#include <string>

#include "warehouse/routing.hpp"

namespace warehouse {
namespace {

constexpr std::int32_t NOOP = 0, LEFT = 1, RIGHT = 2, FORWARD = 3, TOGGLE = 4;
constexpr std::int32_t AGV = 0, PICKER = 1;
constexpr std::int32_t MODE_FREE = 0, MODE_LOADED = 1, MODE_PICKER = 2;
// kTurn[heading][wanted]: headings clockwise up, right, down, left; a half turn is two rights.
constexpr std::int32_t kTurnOf[4] = {FORWARD, LEFT, RIGHT, RIGHT};

// rows * cols as an int32 cell count, refused when it does not fit (65536 x 65536 wrapped to 0)
std::int32_t grid_cells(std::int32_t rows, std::int32_t cols) {
    if (rows <= 0 || cols <= 0) throw std::invalid_argument("GtpKernel: empty grid");
    const std::int64_t cells = static_cast<std::int64_t>(rows) * cols;
    if (cells > std::numeric_limits<std::int32_t>::max()) throw std::invalid_argument("GtpKernel: grid too large");
    return static_cast<std::int32_t>(cells);
}

}  // namespace

GtpKernel::GtpKernel(GtpConfig c)
    : cfg(std::move(c)),
      n(cfg.n_agvs + cfg.n_pickers),
      n_items(static_cast<std::int32_t>(cfg.loc_cell.size()) - cfg.n_delivery),
      n_actions(static_cast<std::int32_t>(cfg.loc_cell.size()) + 1),
      n_cells(grid_cells(cfg.rows, cfg.cols)) {
    for (const auto& p : cfg.passable)
        if (static_cast<std::int32_t>(p.size()) != n_cells)
            throw std::invalid_argument("GtpKernel: passable grids must have rows*cols cells");
    if (static_cast<std::int32_t>(cfg.highway.size()) != n_cells)
        throw std::invalid_argument("GtpKernel: highway must have rows*cols cells");
    if (n_items < 1 || cfg.n_delivery < 0) throw std::invalid_argument("GtpKernel: bad location counts");
    for (auto cell : cfg.loc_cell)
        if (cell < 0 || cell >= n_cells) throw std::invalid_argument("GtpKernel: location cell out of range");
    if (static_cast<std::int64_t>(cfg.status_idx.size()) != 3LL * cfg.n_agvs ||
        static_cast<std::int64_t>(cfg.pos_idx.size()) != 2LL * n ||
        static_cast<std::int64_t>(cfg.target_idx.size()) != 2LL * n ||
        static_cast<std::int32_t>(cfg.rack_order.size()) != n_items)
        throw std::invalid_argument("GtpKernel: observation index arrays have wrong sizes");
    auto in_source = [&](std::int64_t k) { return k >= 0 && k < cfg.source_size; };
    for (auto k : cfg.status_idx) if (!in_source(k)) throw std::invalid_argument("GtpKernel: status_idx out of range");
    for (auto k : cfg.pos_idx) if (!in_source(k)) throw std::invalid_argument("GtpKernel: pos_idx out of range");
    for (auto k : cfg.target_idx) if (!in_source(k)) throw std::invalid_argument("GtpKernel: target_idx out of range");
    if (cfg.rack_offset < 0 || cfg.rack_offset + 2LL * n_items > cfg.source_size)
        throw std::invalid_argument("GtpKernel: rack slots exceed the source vector");
    for (auto it : cfg.rack_order) if (it < 0 || it >= n_items) throw std::invalid_argument("GtpKernel: rack_order out of range");
    if (static_cast<std::int64_t>(cfg.gather_agv.size()) != cfg.n_agvs * cfg.obs_dim_agv ||
        static_cast<std::int64_t>(cfg.gather_picker.size()) != cfg.n_pickers * cfg.obs_dim_picker)
        throw std::invalid_argument("GtpKernel: gather arrays do not match n_agents * obs_dim");
    for (auto k : cfg.gather_agv) if (!in_source(k)) throw std::invalid_argument("GtpKernel: gather_agv out of range");
    for (auto k : cfg.gather_picker) if (!in_source(k)) throw std::invalid_argument("GtpKernel: gather_picker out of range");
    item_of_cell_.assign(n_cells, -1);
    for (std::int32_t i = 0; i < n_items; ++i) item_of_cell_[cfg.loc_cell[cfg.n_delivery + i]] = i;
    delivery_order_.assign(n_cells, -1);
    for (std::int32_t d = 0; d < cfg.n_delivery; ++d) delivery_order_[cfg.loc_cell[d]] = d;
    agv_at_.assign(n_cells, -1);
    picker_at_.assign(n_cells, -1);
    rep_.assign(n_cells, -1);
    kind.assign(n, AGV);
    for (std::int32_t i = cfg.n_agvs; i < n; ++i) kind[i] = PICKER;
    pos.assign(n, 0);
}

void GtpKernel::reset(const std::vector<std::int32_t>& cells, const std::vector<std::int32_t>& headings,
                      const std::vector<std::int32_t>& reqs) {
    if (static_cast<std::int32_t>(cells.size()) != n || static_cast<std::int32_t>(headings.size()) != n)
        throw std::invalid_argument("GtpKernel.reset: need one cell and heading per agent");
    for (auto c : cells) if (c < 0 || c >= n_cells) throw std::invalid_argument("GtpKernel.reset: cell out of range");
    for (auto h : headings) if (h < 0 || h > 3) throw std::invalid_argument("GtpKernel.reset: heading out of range");
    for (auto s : reqs) if (s < 0 || s >= n_items) throw std::invalid_argument("GtpKernel.reset: shelf out of range");
    for (auto p : pos) agv_at_[p] = picker_at_[p] = -1;
    pos = cells;
    head = headings;
    busy.assign(n, 0);
    target.assign(n, -1);
    path.assign(n, {});
    fixing.assign(n, 0);
    stuck_pos = cells;
    stuck_count.assign(n, 0);
    carrying.assign(n, -1);
    delivered.assign(n, 0);
    req.assign(n, NOOP);
    shelf_loc.resize(n_items);
    shelf_at_cell.assign(n_cells, -1);
    for (std::int32_t s = 0; s < n_items; ++s) {
        shelf_loc[s] = s;
        shelf_at_cell[cfg.loc_cell[cfg.n_delivery + s]] = s;
    }
    requests = reqs;
    requested.assign(n_items, 0);
    for (auto s : requests) requested[s] = 1;
    reward.assign(n, 0.0);
    has_state_ = true;
    pos_start_ = pos;
    rebuild_occupancy();
}

void GtpKernel::set_state(const std::vector<std::int32_t>& cells, const std::vector<std::int32_t>& headings,
                          const std::vector<std::int32_t>& reqs, const std::vector<std::int32_t>& carry_agv,
                          const std::vector<std::int32_t>& carry_item) {
    require_state("set_state");   // it edits a reset episode (its shelves, its occupancy)
    if (static_cast<std::int32_t>(cells.size()) != n || static_cast<std::int32_t>(headings.size()) != n)
        throw std::invalid_argument("GtpKernel.set_state: need one cell and heading per agent");
    for (auto c : cells) if (c < 0 || c >= n_cells) throw std::invalid_argument("GtpKernel.set_state: cell out of range");
    for (auto h : headings) if (h < 0 || h > 3) throw std::invalid_argument("GtpKernel.set_state: heading out of range");
    for (auto s : reqs) if (s < 0 || s >= n_items) throw std::invalid_argument("GtpKernel.set_state: shelf out of range");
    if (carry_agv.size() != carry_item.size())
        throw std::invalid_argument("GtpKernel.set_state: one carried item per carrying AGV");
    for (std::size_t k = 0; k < carry_agv.size(); ++k)
        if (carry_agv[k] < 0 || carry_agv[k] >= cfg.n_agvs || carry_item[k] < 0 || carry_item[k] >= n_items)
            throw std::invalid_argument("GtpKernel.set_state: carrying AGV or item out of range");
    for (auto p : pos) agv_at_[p] = picker_at_[p] = -1;
    pos = cells;
    head = headings;
    stuck_pos = cells;
    std::fill(stuck_count.begin(), stuck_count.end(), 0);
    std::fill(busy.begin(), busy.end(), 0);
    std::fill(target.begin(), target.end(), -1);
    for (auto& p : path) p.clear();
    std::fill(fixing.begin(), fixing.end(), 0);
    std::fill(req.begin(), req.end(), NOOP);
    std::fill(carrying.begin(), carrying.end(), -1);
    std::fill(delivered.begin(), delivered.end(), 0);
    requests = reqs;
    std::fill(requested.begin(), requested.end(), 0);
    for (auto s : requests) requested[s] = 1;
    for (std::size_t k = 0; k < carry_agv.size() && k < carry_item.size(); ++k) {
        const std::int32_t cell = cfg.loc_cell[cfg.n_delivery + carry_item[k]];
        const std::int32_t s = shelf_at_cell[cell];
        if (s < 0) throw std::invalid_argument("GtpKernel.set_state: no shelf on that rack");
        shelf_at_cell[cell] = -1;
        shelf_loc[s] = -1;
        carrying[carry_agv[k]] = s;
    }
    pos_start_ = pos;
    rebuild_occupancy();
}

void GtpKernel::rebuild_occupancy() {
    for (auto p : pos_start_) agv_at_[p] = picker_at_[p] = -1;
    for (std::int32_t i = 0; i < cfg.n_agvs; ++i) agv_at_[pos[i]] = i;
    for (std::int32_t i = cfg.n_agvs; i < n; ++i) picker_at_[pos[i]] = i;
}

void GtpKernel::end_step() {
    require_state("end_step");
    // agv_at_/picker_at_ still hold the start-of-step cells (pos_start_)
    rebuild_occupancy();
    pos_start_ = pos;
}

void GtpKernel::require_state(const char* call) const {
    if (!has_state_) throw std::logic_error(std::string("GtpKernel.") + call + ": no episode yet; call reset() first");
}

std::int32_t GtpKernel::mode(std::int32_t i) const {
    require_state("mode");
    if (i < 0 || i >= n) throw std::out_of_range("GtpKernel.mode: agent " + std::to_string(i) + " out of range");
    if (kind[i] == PICKER) return MODE_PICKER;
    return carrying[i] >= 0 ? MODE_LOADED : MODE_FREE;
}

std::int32_t GtpKernel::micro(std::int32_t i, std::int32_t next) const {
    const std::int32_t d = next - pos[i];
    std::int32_t want;
    if (d == -cfg.cols) want = 0;
    else if (d == 1) want = 1;
    else if (d == cfg.cols) want = 2;
    else if (d == -1) want = 3;
    else throw std::logic_error("GtpKernel: path step is not adjacent");
    return kTurnOf[((head[i] - want) % 4 + 4) % 4];
}

// -- planning ----------------------------------------------------------------------------------
std::vector<std::int32_t> GtpKernel::search(const std::vector<std::uint8_t>& passable, std::int32_t start,
                                            std::int32_t goal) const {
    const std::int32_t s[2] = {start / cfg.cols, start % cfg.cols};
    const std::int32_t g[2] = {goal / cfg.cols, goal % cfg.cols};
    PathBatch b = grid_paths(passable.data(), cfg.rows, cfg.cols, s, g, 1, cfg.turn_penalty, cfg.first_reached);
    return std::vector<std::int32_t>(b.nodes.begin() + b.offsets[0], b.nodes.begin() + b.offsets[1]);
}

std::vector<std::int32_t> GtpKernel::plan_on(std::int32_t m, std::int32_t start, std::int32_t goal,
                                             const std::vector<std::uint8_t>& passable) const {
    const std::int32_t C = cfg.cols;
    // a goal a picker may not enter that is no rack (a delivery cell, a barred highway cell) has no path, as in
    // TA-RWARE, which frees only a rack goal for pickers (grid_paths itself always lets an agent into its goal);
    // delivery cells are tested as such, since a layout drawn by hand does not count them as highway
    if (m == MODE_PICKER && !cfg.passable[m][goal] && (cfg.highway[goal] || delivery_order_[goal] >= 0)) return {};
    if (m == MODE_PICKER && !cfg.highway[start]) {
        const std::int32_t sr = start / C, sc = start % C, gr = goal / C, gc = goal % C;
        if (gr == sr && std::abs(gc - sc) == 1) {
            std::int32_t shifted = -1;
            if (sc - 1 >= 0 && cfg.highway[start - 1]) shifted = start - 1;
            if (sc + 1 < C && cfg.highway[start + 1]) shifted = start + 1;
            if (shifted >= 0) {
                std::vector<std::uint8_t> grid(passable);
                grid[start] = 0;
                grid[shifted] = 1;
                return search(grid, shifted, goal);  // first step leaves the rack
            }
        }
    }
    std::vector<std::int32_t> p = search(passable, start, goal);
    if (!p.empty()) p.erase(p.begin());
    return p;
}

const std::vector<std::int32_t>& GtpKernel::plan(std::int32_t m, std::int32_t start, std::int32_t goal) {
    const std::uint64_t key = (static_cast<std::uint64_t>(m) << 56) | (static_cast<std::uint64_t>(start) << 28) |
                              static_cast<std::uint64_t>(goal);
    auto it = cache_.find(key);
    if (it != cache_.end()) return it->second;
    return cache_.emplace(key, plan_on(m, start, goal, cfg.passable[m])).first->second;
}

std::int32_t GtpKernel::plan_length(std::int32_t m, std::int32_t start, std::int32_t goal) {
    if (m < 0 || m > 2 || start < 0 || start >= n_cells || goal < 0 || goal >= n_cells)
        throw std::invalid_argument("GtpKernel.plan_length: mode or cell out of range");
    return static_cast<std::int32_t>(plan(m, start, goal).size());
}

std::vector<std::int32_t> GtpKernel::plan_around(std::int32_t m, std::int32_t start, std::int32_t goal) const {
    std::vector<std::uint8_t> grid(cfg.passable[m]);
    for (auto c : pos_start_) grid[c] = 0;  // start and goal stay enterable: the search allows them
    return plan_on(m, start, goal, grid);
}

// -- phase 1 ----------------------------------------------------------------------------------
void GtpKernel::assign(const std::int64_t* actions, GtpCounters& c) {
    pos_start_ = pos;
    for (std::int32_t i = 0; i < n; ++i) {
        req[i] = NOOP;
        if (fixing[i] > 0) --fixing[i];
        if (!busy[i]) {
            target[i] = -1;
            const std::int64_t a = actions[i];
            if (a) {
                const std::int32_t loc = static_cast<std::int32_t>(a - 1);
                const auto& planned = plan(mode(i), pos[i], cfg.loc_cell[loc]);
                if (!planned.empty()) {
                    path[i].assign(planned.rbegin(), planned.rend());
                    busy[i] = 1;
                    target[i] = loc;
                    req[i] = micro(i, path[i].back());
                    stuck_pos[i] = pos[i];
                    stuck_count[i] = 0;
                }
            }
            continue;
        }
        auto& p = path[i];
        if (p.empty()) {
            if (kind[i] == AGV) req[i] = TOGGLE;
            else busy[i] = 0;
        } else {
            req[i] = micro(i, p.back());
            if (kind[i] == AGV) ++c.agv_dist; else ++c.picker_dist;
        }
        if (p.size() == 1) {
            const std::int32_t last = p[0];
            if (carrying[i] >= 0 && shelf_at_cell[last] >= 0) {
                req[i] = NOOP;
                busy[i] = 0;
            }
            if (kind[i] == PICKER) {
                const std::int32_t a = agv_at_[last];
                if (a < 0 || req[a] != TOGGLE) {
                    req[i] = NOOP;
                } else {
                    stuck_pos[i] = pos[i];
                    stuck_count[i] = 0;
                }
            }
        }
    }
}

// -- phase 2 ----------------------------------------------------------------------------------
void GtpKernel::resolve_moves(GtpCounters& c) {
    std::vector<std::int32_t> want(n);
    for (std::int32_t i = 0; i < n; ++i) want[i] = req[i] == FORWARD ? path[i].back() : pos[i];
    for (std::int32_t i = cfg.n_agvs; i < n; ++i) rep_[pos[i]] = i;
    for (std::int32_t i = 0; i < cfg.n_agvs; ++i) rep_[pos[i]] = agv_at_[pos[i]];
    constexpr std::int32_t UNSET = INT_MIN;
    std::vector<std::int32_t> root(n, UNSET), depth(n, 0), on_trail(n, -1), trail, visited;
    std::vector<std::vector<std::int32_t>> cycles;
    for (std::int32_t i0 = 0; i0 < n; ++i0) {
        if (rep_[pos[i0]] != i0 || root[i0] != UNSET) continue;
        trail.clear();
        visited.clear();
        std::int32_t i = i0, r = 0, d = 0;
        while (true) {
            if (root[i] != UNSET) { r = root[i]; d = depth[i]; break; }
            if (on_trail[i] >= 0) {
                std::vector<std::int32_t> cyc(trail.begin() + on_trail[i], trail.end());
                r = -1 - static_cast<std::int32_t>(cycles.size());
                for (auto j : cyc) { root[j] = r; depth[j] = 0; }
                cycles.push_back(std::move(cyc));
                trail.resize(on_trail[i]);
                d = 0;
                break;
            }
            on_trail[i] = static_cast<std::int32_t>(trail.size());
            trail.push_back(i);
            visited.push_back(i);
            const std::int32_t t = want[i];
            const std::int32_t nxt = t == pos[i] ? i : rep_[t];
            if (nxt < 0) { r = t; d = 0; break; }  // a free cell ends the chain
            i = nxt;
        }
        for (auto it = trail.rbegin(); it != trail.rend(); ++it) { ++d; root[*it] = r; depth[*it] = d; }
        for (auto j : visited) on_trail[j] = -1;
    }
    std::vector<std::uint8_t> committed(n, 0);
    std::vector<std::int32_t> sinks;
    std::unordered_map<std::int32_t, std::int32_t> best;
    for (std::int32_t i = 0; i < n; ++i) {
        const std::int32_t r = root[i];
        if (r == UNSET || r < 0) continue;
        auto it = best.find(r);
        if (it == best.end()) { best.emplace(r, i); sinks.push_back(r); }
        else if (depth[i] > depth[it->second]) it->second = i;  // ascending i: ties keep the lowest
    }
    for (const auto& cyc : cycles)
        if (cyc.size() != 2) for (auto j : cyc) committed[j] = 1;
    for (auto s : sinks) {
        std::int32_t i = best[s];
        while (i >= 0) {
            committed[i] = 1;
            i = rep_[want[i]];
        }
    }
    for (std::int32_t i = 0; i < n; ++i) rep_[pos[i]] = -1;
    clash_rules(want, committed, c);
}

void GtpKernel::clash_rules(const std::vector<std::int32_t>& want, std::vector<std::uint8_t>& committed,
                            GtpCounters& c) {
    std::unordered_map<std::int32_t, std::int32_t> seen;
    for (std::int32_t i = 0; i < n; ++i) {
        ++seen[pos[i]];
        if (want[i] != pos[i]) ++seen[want[i]];
    }
    std::vector<std::int32_t> involved;
    for (std::int32_t i = 0; i < n; ++i)
        if (seen[pos[i]] > 1 || seen[want[i]] > 1) involved.push_back(i);
    if (involved.size() > 1) {
        for (auto a : involved) {
            for (auto o : involved) {
                if (a == o) continue;
                const std::int32_t a_new = req[a] == FORWARD ? path[a].back() : pos[a];
                const std::int32_t o_new = req[o] == FORWARD ? path[o].back() : pos[o];
                if (!(!path[a].empty() && (a_new == pos[o] || a_new == o_new))) continue;
                if (!cfg.highway[a_new] && kind[a] != kind[o]) {
                    const auto& layer = kind[a] == PICKER ? picker_at_ : agv_at_;
                    const std::int32_t there = layer[a_new];
                    if (there < 0 || there == a) {
                        committed[a] = 1;
                        continue;
                    }
                }
                if (a_new == pos[o]) {
                    req[a] = NOOP;
                    if ((o_new == pos[a] || o_new == a_new) && req[o] != LEFT && req[o] != RIGHT) {
                        if (fixing[o] == 0) {
                            ++c.clashes;
                            fixing[a] = cfg.fixing_steps;
                            auto repaired = plan_around(mode(a), pos[a], path[a][0]);
                            if (!repaired.empty()) path[a].assign(repaired.rbegin(), repaired.rend());
                            else fixing[a] = 0;
                        }
                    }
                } else if (a_new == o_new && a_new != pos[a]) {
                    if (fixing[a] == 0 && fixing[o] == 0) {
                        req[a] = NOOP;
                        fixing[a] = cfg.fixing_steps;
                    }
                }
            }
        }
    }
    for (std::int32_t i = 0; i < n; ++i)
        if (!committed[i]) req[i] = NOOP;
}

// -- phase 3 ----------------------------------------------------------------------------------
void GtpKernel::resolve_stuck(GtpCounters& c) {
    const std::int32_t lo = cfg.stuck_threshold, hi = cfg.stuck_release;
    for (std::int32_t i = 0; i < n; ++i) {
        const std::int32_t r = req[i];
        if (!busy[i] || r == LEFT || r == RIGHT || (r == TOGGLE && delivery_order_[pos[i]] < 0)) continue;
        if (pos[i] == stuck_pos[i]) ++stuck_count[i];
        else { stuck_count[i] = 0; stuck_pos[i] = pos[i]; }
        const std::int32_t count = stuck_count[i];
        if (lo < count && count < hi) {
            req[i] = NOOP;
            if (!path[i].empty()) {
                auto repaired = plan_around(mode(i), pos[i], path[i][0]);
                if (!repaired.empty()) {
                    path[i].assign(repaired.rbegin(), repaired.rend());
                    if (repaired.size() != 1) { stuck_count[i] = 0; stuck_pos[i] = pos[i]; }
                    continue;
                }
            } else {
                ++c.stucks;
                busy[i] = 0;
                stuck_count[i] = 0;
            }
        }
        if (stuck_count[i] > hi) {
            ++c.stucks;
            stuck_count[i] = 0;
            stuck_pos[i] = pos[i];
            req[i] = NOOP;
            busy[i] = 0;
        }
    }
}

// -- phase 4 ----------------------------------------------------------------------------------
void GtpKernel::execute(GtpCounters& c) {
    for (std::int32_t i = 0; i < n; ++i) {
        const std::int32_t r = req[i];
        if (r == NOOP) continue;
        if (r == FORWARD) {
            pos[i] = path[i].back();
            path[i].pop_back();
            if (kind[i] == AGV) ++c.agv_moves; else ++c.picker_moves;
        } else if (r == RIGHT) {
            head[i] = (head[i] + 1) % 4;
        } else if (r == LEFT) {
            head[i] = (head[i] + 3) % 4;
        } else if (r == TOGGLE) {
            const std::int32_t cell = pos[i];
            const std::int32_t picker = picker_at_[cell];  // present since the start of the step
            if (carrying[i] < 0) {
                const std::int32_t shelf = shelf_at_cell[cell];
                if (shelf < 0) {
                    busy[i] = 0;
                } else if (picker >= 0) {
                    shelf_at_cell[cell] = -1;
                    shelf_loc[shelf] = -1;
                    carrying[i] = shelf;
                    busy[i] = 0;
                    reward[picker] += 0.1;
                    ++c.loads;
                }
            } else {
                if (delivery_order_[cell] >= 0 || shelf_at_cell[cell] >= 0) {
                    busy[i] = 0;
                } else if (!cfg.highway[cell] && picker >= 0) {
                    const std::int32_t shelf = carrying[i];
                    shelf_at_cell[cell] = shelf;
                    shelf_loc[shelf] = item_of_cell_[cell];
                    carrying[i] = -1;
                    delivered[i] = 0;
                    busy[i] = 0;
                    reward[picker] += 0.1;
                    ++c.unloads;
                }
            }
        }
    }
}

GtpCounters GtpKernel::step(const std::int64_t* in, bool enforce_mask) {
    require_state("step");
    GtpCounters c;
    std::vector<std::int64_t> actions(in, in + n);
    for (std::int32_t i = 0; i < n; ++i) {
        if (actions[i] < 0 || actions[i] >= n_actions) {
            const bool agv = i < cfg.n_agvs;
            throw std::invalid_argument(std::string(agv ? "agv_" : "picker_") +
                                        std::to_string(agv ? i : i - cfg.n_agvs) + ": action " +
                                        std::to_string(actions[i]) + " out of range; valid actions are 0.." +
                                        std::to_string(n_actions - 1));
        }
        if (enforce_mask && actions[i] && !busy[i] && !last_mask_.empty() &&
            !last_mask_[static_cast<std::int64_t>(i) * n_actions + actions[i]]) {
            actions[i] = 0;
            ++c.invalid;
        }
    }
    reward.assign(n, -0.001);
    assign(actions.data(), c);
    resolve_moves(c);
    resolve_stuck(c);
    execute(c);
    for (std::int32_t i = 0; i < n; ++i) {
        const bool still = req[i] == NOOP || req[i] == TOGGLE;
        if (i < cfg.n_agvs) {
            c.agv_idle += still;
            const std::int32_t at = cfg.delivery_lag ? pos_start_[i] : pos[i];
            if (carrying[i] >= 0 && delivery_order_[at] >= 0 && requested[carrying[i]]) ++c.deliverers;
        } else {
            c.picker_idle += still;
        }
    }
    return c;
}

// -- phase 5 ----------------------------------------------------------------------------------
std::vector<std::int32_t> GtpKernel::deliverers() const {
    require_state("deliverers");
    std::vector<std::pair<std::int32_t, std::int32_t>> at_goal;
    for (std::int32_t i = 0; i < cfg.n_agvs; ++i) {
        const std::int32_t at = cfg.delivery_lag ? pos_start_[i] : pos[i];
        if (carrying[i] >= 0 && delivery_order_[at] >= 0 && requested[carrying[i]])
            at_goal.emplace_back(delivery_order_[at], i);
    }
    std::sort(at_goal.begin(), at_goal.end());
    std::vector<std::int32_t> out;
    for (const auto& g : at_goal) out.push_back(g.second);
    return out;
}

std::vector<std::int32_t> GtpKernel::free_shelves() const {
    require_state("free_shelves");
    std::vector<std::uint8_t> ok(n_items, 1);
    for (std::int32_t s = 0; s < n_items; ++s) ok[s] = !requested[s];
    for (std::int32_t i = 0; i < cfg.n_agvs; ++i) if (carrying[i] >= 0) ok[carrying[i]] = 0;
    std::vector<std::int32_t> out;
    for (std::int32_t s = 0; s < n_items; ++s) if (ok[s]) out.push_back(s);
    return out;
}

void GtpKernel::deliver(std::int32_t agv, std::int32_t new_shelf) {
    require_state("deliver");
    if (agv < 0 || agv >= cfg.n_agvs || carrying[agv] < 0)
        throw std::invalid_argument("GtpKernel.deliver: agent carries nothing");
    if (new_shelf < 0 || new_shelf >= n_items) throw std::invalid_argument("GtpKernel.deliver: shelf out of range");
    const std::int32_t shelf = carrying[agv];
    auto it = std::find(requests.begin(), requests.end(), shelf);
    if (it == requests.end()) throw std::invalid_argument("GtpKernel.deliver: shelf is not requested");
    *it = new_shelf;
    requested[shelf] = 0;
    requested[new_shelf] = 1;
    if (!delivered[agv]) {
        delivered[agv] = 1;
        reward[agv] += 1.0;
    }
}

// -- outputs ----------------------------------------------------------------------------------
void GtpKernel::write_outputs(float* S, float* obs_agv, float* obs_picker, std::int8_t* mask, float* rew,
                              std::uint8_t* busy_out, std::uint8_t* empty) {
    GtpOutputs out;
    out.source = S;
    out.obs_agv = obs_agv;
    out.obs_picker = obs_picker;
    out.mask_agv = mask;
    out.mask_picker = mask + static_cast<std::int64_t>(cfg.n_agvs) * n_actions;
    out.reward_agv = rew;
    out.reward_picker = rew + cfg.n_agvs;
    out.busy = busy_out;
    out.empty = empty;
    write_outputs(out);
}

void GtpKernel::write_outputs(const GtpOutputs& out) {
    require_state("write_outputs");
    if (!out.source || !out.mask_agv || !out.mask_picker || !out.empty)
        throw std::invalid_argument("GtpKernel.write_outputs: source, masks and empty racks are required");
    const std::int32_t C = cfg.cols, nd = cfg.n_delivery, A = n_actions, na = cfg.n_agvs;
    float* S = out.source;
    std::int8_t* mask_agv = out.mask_agv;
    std::int8_t* mask_picker = out.mask_picker;
    std::uint8_t* empty = out.empty;
    std::fill(S, S + cfg.source_size, 0.0f);
    for (std::int32_t i = 0; i < n; ++i) {
        S[cfg.pos_idx[2 * i]] = static_cast<float>(pos[i] / C);
        S[cfg.pos_idx[2 * i + 1]] = static_cast<float>(pos[i] % C);
        if (target[i] >= 0) {
            const std::int32_t cell = cfg.loc_cell[target[i]];
            S[cfg.target_idx[2 * i]] = static_cast<float>(cell / C);
            S[cfg.target_idx[2 * i + 1]] = static_cast<float>(cell % C);
        }
        const bool agv = i < na;
        float* rew = agv ? out.reward_agv : out.reward_picker;
        std::uint8_t* idle = agv ? out.idle_agv : out.idle_picker;
        const std::int32_t j = agv ? i : i - na;
        if (rew) rew[j] = static_cast<float>(reward[i]);
        if (idle) idle[j] = busy[i] ? 0 : 1;
        if (out.busy) out.busy[i] = busy[i] ? 1 : 0;
    }
    for (std::int32_t i = 0; i < na; ++i) {
        const bool carry = carrying[i] >= 0;
        S[cfg.status_idx[3 * i]] = carry ? 1.0f : 0.0f;
        S[cfg.status_idx[3 * i + 1]] = (carry && requested[carrying[i]]) ? 1.0f : 0.0f;
        S[cfg.status_idx[3 * i + 2]] = req[i] == TOGGLE ? 1.0f : 0.0f;
    }
    occupied_.resize(n_items);
    req_loc_.resize(n_items);
    for (std::int32_t l = 0; l < n_items; ++l) {
        const std::int32_t s = shelf_at_cell[cfg.loc_cell[nd + l]];
        occupied_[l] = s >= 0;
        req_loc_[l] = s >= 0 && requested[s];
        empty[l] = !occupied_[l];
    }
    for (std::int32_t k = 0; k < n_items; ++k) {
        const std::int64_t item = cfg.rack_order[k];
        S[cfg.rack_offset + 2 * k] = occupied_[item];
        S[cfg.rack_offset + 2 * k + 1] = req_loc_[item];
    }
    for (std::int32_t i = 0; i < na; ++i)  // a loaded AGV standing on a rack cell keeps it taken
        if (carrying[i] >= 0 && (req[i] == NOOP || req[i] == TOGGLE) && item_of_cell_[pos[i]] >= 0)
            empty[item_of_cell_[pos[i]]] = 0;
    for (std::int32_t i = 0; i < na; ++i) {
        std::int8_t* row = mask_agv + static_cast<std::int64_t>(i) * A;
        const bool carry = carrying[i] >= 0;
        row[0] = 1;
        for (std::int32_t d = 0; d < nd; ++d) row[1 + d] = carry ? 1 : 0;
        for (std::int32_t l = 0; l < n_items; ++l) row[1 + nd + l] = carry ? empty[l] : req_loc_[l];
    }
    pick_row_.assign(A, 0);
    for (std::int32_t i = 0; i < na; ++i) {
        if (target[i] >= nd) {
            for (std::int32_t j = 0; j < na; ++j) mask_agv[static_cast<std::int64_t>(j) * A + 1 + target[i]] = 0;
            pick_row_[1 + target[i]] = 1;
        }
    }
    for (std::int32_t i = na; i < n; ++i)
        if (target[i] >= nd) pick_row_[1 + target[i]] = 0;
    pick_row_[0] = 1;
    for (std::int32_t p = 0; p < cfg.n_pickers; ++p)
        std::copy(pick_row_.begin(), pick_row_.end(), mask_picker + static_cast<std::int64_t>(p) * A);
    const std::int64_t agv_cells = static_cast<std::int64_t>(na) * A;
    last_mask_.resize(static_cast<std::size_t>(n) * A);
    std::copy(mask_agv, mask_agv + agv_cells, last_mask_.begin());
    std::copy(mask_picker, mask_picker + static_cast<std::int64_t>(cfg.n_pickers) * A, last_mask_.begin() + agv_cells);
    if (out.obs_agv)
        for (std::size_t j = 0; j < cfg.gather_agv.size(); ++j) out.obs_agv[j] = S[cfg.gather_agv[j]];
    if (out.obs_picker)
        for (std::size_t j = 0; j < cfg.gather_picker.size(); ++j) out.obs_picker[j] = S[cfg.gather_picker[j]];
}

}  // namespace warehouse
