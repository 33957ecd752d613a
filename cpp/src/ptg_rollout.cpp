// The rollout planner's try: events.py's simulation, env.py's step and CN's choices on plain arrays.
// Each function names the Python code it follows; keep the arithmetic in the same order, or the
// tries stop matching the Python ones bit for bit.
#include "warehouse/ptg_rollout.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace warehouse {
namespace {

// events.py's states and event kinds
enum AgvState { A_IDLE = 0, A_TRAVEL, A_QUEUED, A_PICKED, A_DEPOT, A_RETIRED };
enum PickerState { P_IDLE = 0, P_WALK, P_WAIT, P_PICK };
enum EventKind { E_AGV_ARRIVE = 0, E_PICKER_ARRIVE, E_PICK_DONE, E_DEPOT_DONE, E_ORDER_RELEASE };

constexpr double kInf = std::numeric_limits<double>::infinity();

// heapq's order: earliest time first, then the earliest pushed
struct Later {
    bool operator()(const PtgEvent& a, const PtgEvent& b) const {
        return a.t > b.t || (a.t == b.t && a.seq > b.seq);
    }
};

void need(bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("ptg rollout: " + what);
}

template <class T>
void need_size(const std::vector<T>& v, std::size_t n, const char* name) {
    need(v.size() == n, std::string(name) + " has " + std::to_string(v.size()) + " elements, expected " +
                            std::to_string(n));
}

// The copy a try plays: PTGSim + the parts of PTGEnv.step and CoordinatedNearest.act that decide what happens.
class Twin {
public:
    Twin(const PtgModel& m, const PtgState& s, PtgDraws* draws) : m_(m), s_(s), draws_(draws) {}

    PtgState& state() { return s_; }

    // PTGSim._replace_future via RolloutCN: orders [0, next_order) stay, the rest are the given ones
    void replace_future(const std::vector<std::int64_t>& offsets, const std::vector<int>& locs,
                        const std::vector<int>& units) {
        need(!offsets.empty() && offsets.front() == 0 && static_cast<std::size_t>(offsets.back()) == locs.size() &&
                 units.size() == locs.size(),
             "future orders: offsets must start at 0 and end at the number of lines, one unit count per line");
        for (std::size_t o = 0; o + 1 < offsets.size(); ++o)   // all of them before any line is read
            need(offsets[o + 1] > offsets[o] && static_cast<std::size_t>(offsets[o + 1]) <= locs.size(),
                 "future orders: offsets must increase (no order without lines) up to the number of lines");
        const int k = s_.next_order;
        const std::int64_t keep = s_.order_offsets[k];
        s_.order_offsets.resize(k + 1);
        s_.order_locs.resize(keep);
        s_.order_units.resize(keep);
        for (std::size_t o = 0; o + 1 < offsets.size(); ++o) {
            need(offsets[o + 1] > offsets[o], "future orders: an order without lines");
            for (std::int64_t j = offsets[o]; j < offsets[o + 1]; ++j) {
                need(locs[j] >= m_.n_delivery && locs[j] < m_.L, "future orders: a line outside the item locations");
                s_.order_locs.push_back(locs[j]);
                s_.order_units.push_back(units[j]);
            }
            s_.order_offsets.push_back(keep + offsets[o + 1]);
        }
        // Python indexes release_t with the order id: it must cover every order (resampled draws keep the count)
        need(static_cast<int>(s_.release_t.size()) >= s_.n_orders(), "future orders: more orders than release times");
    }

    // PTGEnv.step(actions), trusting that the actions are legal (CN's, or the planner's from the mask)
    void step(const std::int64_t* agv_action, const std::int64_t* picker_action) {
        const int V = m_.V, P = m_.P;
        // Python checks picker moves against the mask as it was before this step's AGV moves; a legal
        // action passes both, so only the no-op and busy rules matter here.
        fresh_ = false;
        bool new_option = false;
        for (int v = 0; v < V; ++v) {
            const std::int64_t a = agv_action[v];
            if (a == 0) continue;
            need(a > 0 && a <= m_.L, "agv action out of range");
            if (s_.agv_state[v] != A_IDLE) continue;   // busy: ignored
            need(s_.agv_mask[static_cast<std::size_t>(v) * (m_.L + 1) + a] != 0, "agv action masked out");
            const int loc = static_cast<int>(a - 1);
            if (loc >= m_.n_delivery && s_.loc_agv_count[loc] == 0 && s_.loc_picker[loc] < 0) new_option = true;
            agv_go(v, loc);
        }
        for (int p = 0; p < P; ++p) {
            const std::int64_t a = picker_action[p];
            if (a == 0) continue;
            need(a > 0 && a <= m_.L, "picker action out of range");
            if (s_.pk_state[p] != P_IDLE) continue;
            const int loc = static_cast<int>(a - 1);
            if (s_.loc_picker[loc] >= 0) continue;   // taken this step by a lower-index picker
            picker_go(p, loc);
        }
        if (!(new_option && any_picker_idle())) {
            run_until_fresh();
            if (!fresh_ && s_.heap.empty() && !all_done()) s_.t += m_.idle_tick_s;
        }
        s_.steps += 1;
        if (all_done() || s_.t >= m_.max_time_s || (m_.max_steps >= 0 && s_.steps >= m_.max_steps)) s_.done = true;
    }

    // CoordinatedNearest.act on the masks PTGEnv._masks would return
    void cn_act(std::vector<std::int64_t>& agv, std::vector<std::int64_t>& picker) {
        const int V = m_.V, P = m_.P, L = m_.L, nd = m_.n_delivery;
        std::fill(agv.begin(), agv.end(), 0);
        std::fill(picker.begin(), picker.end(), 0);
        bool walk_ready = false;
        for (int v = 0; v < V; ++v) {
            const std::uint8_t* row = &s_.agv_mask[static_cast<std::size_t>(v) * (L + 1) + 1];
            // Does the AGV choose, and among items? Two OR-reductions vectorise; a byte-by-byte scan setting two flags
            // took two thirds of a try (every AGV's row is scanned at every step, busy ones' all zero).
            std::uint8_t delivery_bits = 0, item_bits = 0;
            for (int l = 0; l < nd; ++l) delivery_bits |= row[l];
            for (int l = nd; l < L; ++l) item_bits |= row[l];
            const bool items = item_bits != 0;
            if (!items && delivery_bits == 0) continue;
            const double* d = &m_.from[static_cast<std::size_t>(s_.cur[v]) * L];
            if (items && !walk_ready) {
                picker_walk();
                walk_ready = true;
            }
            int best = -1;
            double best_score = kInf;
            for (int l = 0; l < L; ++l) {   // np.argmin of np.where(valid, score, inf): the first minimum
                const double score = !row[l] ? kInf : items ? d[l] + m_.cn_weight * walk(l) : d[l];
                if (best < 0 || score < best_score) {
                    best = l;
                    best_score = score;
                }
            }
            agv[v] = best + 1;
        }
        if (s_.n_pk_opts <= 0) return;   // no picker has a location to choose
        // Every idle picker's mask is pk_row (PTGEnv._masks), so whether it has a choice is one question.
        bool any_option = false;
        for (int l = 0; l < L && !any_option; ++l) any_option = s_.pk_row[l + 1] != 0;
        if (!any_option) return;
        agv_there();
        taken_.assign(L, 0);
        const double t = s_.t;
        for (int p = 0; p < P; ++p) {
            if (s_.pk_state[p] != P_IDLE) continue;
            const double* d = &m_.from[static_cast<std::size_t>(s_.cur[V + p]) * L];
            int best = -1;
            double best_start = kInf;
            for (int l = 0; l < L; ++l) {
                const bool valid = s_.pk_row[l + 1] != 0 && !taken_[l];
                const double start = valid ? std::max(t + d[l] / m_.picker_speed, there_[l]) : kInf;
                if (valid && (best < 0 || start < best_start)) {
                    best = l;
                    best_start = start;
                }
            }
            if (best < 0) continue;
            picker[p] = best + 1;
            taken_[best] = 1;
        }
    }

private:
    bool all_done() const { return s_.orders_done >= s_.n_orders(); }

    bool any_picker_idle() const {
        for (int p = 0; p < m_.P; ++p)
            if (s_.pk_state[p] == P_IDLE) return true;
        return false;
    }

    void push(double t, int kind, int agent) {
        s_.heap.push_back(PtgEvent{t, s_.seq, kind, agent});
        std::push_heap(s_.heap.begin(), s_.heap.end(), Later());
        s_.seq += 1;
    }

    double travel_m(int a, int b) const { return m_.from[static_cast<std::size_t>(a) * m_.L + b]; }

    std::uint8_t* mask_row(int v) { return &s_.agv_mask[static_cast<std::size_t>(v) * (m_.L + 1)]; }

    // PTGSim._upd_pk
    void upd_pk(int loc) {
        const std::uint8_t now = (s_.loc_agv_count[loc] > 0 && s_.loc_picker[loc] < 0) ? 1 : 0;
        if (now != s_.pk_row[loc + 1]) {
            s_.pk_row[loc + 1] = now;
            s_.n_pk_opts += now ? 1 : -1;
        }
    }

    // PTGSim._agv_idle_mask
    void agv_idle_mask(int v) {
        std::uint8_t* row = mask_row(v);
        const std::uint8_t* needs = &s_.agv_need[static_cast<std::size_t>(v) * m_.L];
        for (int l = 0; l < m_.L; ++l) row[l + 1] = needs[l];
        if (s_.agv_remaining[v] == 0 && s_.agv_order[v] >= 0)
            for (int l = 0; l < m_.n_delivery; ++l) row[l + 1] = 1;
    }

    // PTGSim._assign_next_order
    bool assign_next_order(int v) {
        if (s_.next_order >= s_.n_orders() || s_.release_t[s_.next_order] > s_.t) {
            s_.agv_state[v] = A_RETIRED;
            s_.agv_order[v] = -1;
            std::uint8_t* row = mask_row(v);
            for (int l = 0; l < m_.L; ++l) row[l + 1] = 0;
            return false;
        }
        const int k = s_.next_order++;
        s_.agv_order[v] = k;
        const std::size_t base = static_cast<std::size_t>(v) * m_.L;
        for (std::int64_t j = s_.order_offsets[k]; j < s_.order_offsets[k + 1]; ++j) {
            s_.agv_need[base + s_.order_locs[j]] = 1;
            s_.agv_units[base + s_.order_locs[j]] = s_.order_units[j];
        }
        s_.agv_remaining[v] = static_cast<int>(s_.order_offsets[k + 1] - s_.order_offsets[k]);
        s_.agv_state[v] = A_IDLE;
        agv_idle_mask(v);
        return true;
    }

    // PTGSim.agv_go
    void agv_go(int v, int loc) {
        const double d = travel_m(s_.cur[v], loc);
        s_.tgt[v] = loc;
        s_.agv_state[v] = A_TRAVEL;
        s_.agv_arrive_t[v] = s_.t + d / m_.agv_speed;
        std::uint8_t* row = mask_row(v);
        for (int l = 0; l < m_.L; ++l) row[l + 1] = 0;
        if (loc >= m_.n_delivery) {
            s_.loc_agv_count[loc] += 1;
            upd_pk(loc);
        }
        push(s_.agv_arrive_t[v], E_AGV_ARRIVE, v);
    }

    // PTGSim.picker_go
    void picker_go(int p, int loc) {
        const int i = m_.V + p;
        const double d = travel_m(s_.cur[i], loc);
        const double dt = d / m_.picker_speed;
        s_.tgt[i] = loc;
        s_.pk_state[p] = P_WALK;
        s_.loc_picker[loc] = p;
        upd_pk(loc);
        push(s_.t + dt, E_PICKER_ARRIVE, p);
    }

    // PTGSim.run_until_fresh: every event of one instant together
    void run_until_fresh() {
        auto& heap = s_.heap;
        while (!heap.empty()) {
            const double t = heap.front().t;
            while (!heap.empty() && heap.front().t == t) {
                std::pop_heap(heap.begin(), heap.end(), Later());
                const PtgEvent e = heap.back();
                heap.pop_back();
                s_.t = t;
                switch (e.kind) {
                    case E_AGV_ARRIVE: agv_arrive(e.agent); break;
                    case E_PICKER_ARRIVE: picker_arrive(e.agent); break;
                    case E_PICK_DONE: pick_done(e.agent); break;
                    case E_DEPOT_DONE: depot_done(e.agent); break;
                    default: order_released(); break;
                }
            }
            if (fresh_ || s_.t >= m_.max_time_s) return;
        }
    }

    // PTGSim._start_pick and pick_duration
    void start_pick(int p, int v, int loc) {
        const int units = s_.agv_units[static_cast<std::size_t>(v) * m_.L + loc];
        const double base = m_.pick_s + m_.pick_unit_s * std::max(units - 1, 0);
        double dur = base;
        if (m_.pick_noise != 0 && base > 0) {   // Python draws only then
            double f;
            if (draws_ != nullptr) {
                f = draws_->pick_factor();
            } else {
                const auto& factors = *s_.pick_factors;
                need(s_.next_factor < factors.size(), "the snapshot's pick-time draws ran out (too few pick_factors)");
                f = factors[s_.next_factor++];
            }
            dur = m_.pick_noise == 1 ? std::max(0.0, base * f) : base * f;
        }
        const double blocked = s_.loc_blocked_until[loc] - s_.t;
        if (blocked > 0) dur += blocked;   // the location is being replenished: wait for it, then pick
        s_.pk_state[p] = P_PICK;
        s_.pk_serving[p] = v;
        s_.agv_state[v] = A_PICKED;
        push(s_.t + dur, E_PICK_DONE, p);
    }

    // PTGSim._agv_arrive
    void agv_arrive(int v) {
        const int loc = s_.tgt[v];
        s_.cur[v] = loc;
        if (loc < m_.n_delivery) {
            s_.agv_state[v] = A_DEPOT;
            push(s_.t + m_.depot_s, E_DEPOT_DONE, v);
            return;
        }
        auto& q = s_.queues[loc];
        q.push_back(v);
        s_.agv_state[v] = A_QUEUED;
        const int p = s_.loc_picker[loc];
        if (q.size() == 1) {
            if (p >= 0 && s_.pk_state[p] == P_WAIT)
                start_pick(p, v, loc);
            else if (p < 0 && any_picker_idle())
                fresh_ = true;   // a waiting AGV is news to idle pickers
        }
    }

    // PTGSim._picker_arrive
    void picker_arrive(int p) {
        const int i = m_.V + p;
        const int loc = s_.tgt[i];
        s_.cur[i] = loc;
        const auto& q = s_.queues[loc];
        if (!q.empty() && s_.agv_state[q.front()] == A_QUEUED)
            start_pick(p, q.front(), loc);
        else
            s_.pk_state[p] = P_WAIT;
    }

    // PTGSim._pick_done
    void pick_done(int p) {
        const int v = s_.pk_serving[p];
        const int loc = s_.tgt[m_.V + p];
        auto& q = s_.queues[loc];
        q.erase(q.begin());   // the head leaves
        s_.lines_done += 1;
        if (m_.replenish_p > 0 && draws_->uniform() < m_.replenish_p) s_.loc_blocked_until[loc] = s_.t + m_.replenish_s;
        s_.agv_need[static_cast<std::size_t>(v) * m_.L + loc] = 0;
        s_.agv_remaining[v] -= 1;
        s_.agv_state[v] = A_IDLE;
        s_.tgt[v] = -1;
        agv_idle_mask(v);
        s_.loc_agv_count[loc] -= 1;
        s_.pk_state[p] = P_IDLE;
        s_.tgt[m_.V + p] = -1;
        s_.pk_serving[p] = -1;
        s_.loc_picker[loc] = -1;
        upd_pk(loc);
        fresh_ = true;
    }

    // PTGSim._depot_done
    void depot_done(int v) {
        s_.orders_done += 1;
        s_.tgt[v] = -1;
        if (assign_next_order(v)) fresh_ = true;
    }

    // PTGSim._order_released: the lowest-index AGV waiting for an order takes it
    void order_released() {
        for (int v = 0; v < m_.V; ++v) {
            if (s_.agv_state[v] == A_RETIRED && s_.agv_order[v] < 0) {
                if (assign_next_order(v)) fresh_ = true;
                return;
            }
        }
    }

    // CoordinatedNearest.picker_walk: metres from each location to the nearest picker (target, else where it
    // stands). Only the locations an AGV may choose are scored, a handful of the L, so the pickers' locations are
    // noted here and walk(l) takes the minimum at l alone (the whole row every step took a quarter of a try).
    void picker_walk() {
        const int V = m_.V;
        walk_at_.resize(m_.P);
        for (int p = 0; p < m_.P; ++p) walk_at_[p] = s_.tgt[V + p] >= 0 ? s_.tgt[V + p] : s_.cur[V + p];
    }

    double walk(int l) const {
        double w = kInf;   // numpy's minimum over the pickers, in their order (a minimum is exact in any order)
        for (int at : walk_at_) w = std::min(w, m_.from[static_cast<std::size_t>(at) * m_.L + l]);
        return w;
    }

    // CoordinatedNearest.agv_there: when an AGV headed to each location is there (now, where none is headed)
    void agv_there() {
        // Python: inf everywhere, the earliest arrival where AGVs are headed, then now wherever it is not finite.
        // Only the headed-to locations can hold anything but now, so only they are touched after the fill (a
        // pass over every location testing isfinite took an eighth of a try).
        there_.assign(m_.L, s_.t);
        headed_.clear();
        for (int v = 0; v < m_.V; ++v) {
            const int l = s_.tgt[v];
            if (l < 0) continue;
            const double at = std::max(s_.agv_arrive_t[v], s_.t);
            if (std::find(headed_.begin(), headed_.end(), l) == headed_.end()) {
                headed_.push_back(l);
                there_[l] = at;
            } else {
                there_[l] = std::min(there_[l], at);
            }
        }
        for (int l : headed_)
            if (!std::isfinite(there_[l])) there_[l] = s_.t;
    }

    const PtgModel& m_;
    PtgState s_;
    PtgDraws* draws_;
    bool fresh_ = false;
    std::vector<double> there_;
    std::vector<int> headed_;   // agv_there's locations that some AGV is headed to
    std::vector<int> walk_at_;  // where each picker stands or heads, for walk()
    std::vector<std::uint8_t> taken_;
};

}  // namespace

void PtgModel::check() const {
    need(V >= 1 && P >= 0 && L >= 1 && n_delivery >= 1 && n_delivery < L,
         "model: needs V >= 1 AGVs, P >= 0 pickers and 1 <= n_delivery < L locations");
    need_size(from, static_cast<std::size_t>(L) * L, "model.from");
    need(agv_speed > 0 && picker_speed > 0, "model: speeds must be > 0");
    need(pick_s >= 0 && pick_unit_s >= 0 && depot_s >= 0 && idle_tick_s > 0, "model: times must be >= 0");
    need(pick_noise >= 0 && pick_noise <= 2, "model: pick_noise must be 0 (none), 1 (normal) or 2 (lognormal, uniform)");
    need(replenish_p >= 0 && replenish_p <= 1 && replenish_s >= 0, "model: replenish_p must be in [0, 1], replenish_s >= 0");
}

void PtgState::check(const PtgModel& m) const {
    const std::size_t V = m.V, P = m.P, L = m.L;
    need(!order_offsets.empty() && order_offsets.front() == 0 &&
             static_cast<std::size_t>(order_offsets.back()) == order_locs.size() &&
             order_units.size() == order_locs.size(),
         "state: order offsets must start at 0 and end at the number of lines, one unit count per line");
    need(next_order >= 0 && next_order <= n_orders(), "state: next_order outside the orders");
    need(static_cast<int>(release_t.size()) >= n_orders(), "state: fewer release times than orders");
    need_size(cur, V + P, "state.cur");
    need_size(tgt, V + P, "state.tgt");
    for (std::size_t i = 0; i < V + P; ++i)
        need(cur[i] >= 0 && cur[i] < m.L && tgt[i] >= -1 && tgt[i] < m.L, "state: an agent outside the locations");
    need_size(agv_state, V, "state.agv_state");
    need_size(agv_order, V, "state.agv_order");
    need_size(agv_remaining, V, "state.agv_remaining");
    need_size(agv_need, V * L, "state.agv_need");
    need_size(agv_units, V * L, "state.agv_units");
    need_size(agv_arrive_t, V, "state.agv_arrive_t");
    need_size(pk_state, P, "state.pk_state");
    need_size(pk_serving, P, "state.pk_serving");
    need_size(loc_agv_count, L, "state.loc_agv_count");
    need_size(loc_picker, L, "state.loc_picker");
    need_size(queues, L, "state.queues");
    need_size(agv_mask, V * (L + 1), "state.agv_mask");
    need_size(pk_row, L + 1, "state.pk_row");
    // Ids index arrays without bounds checks later: every one is checked here, once per snapshot, and so is
    // what each event's handler indexes with them (ASan found a pick done by a picker serving no AGV).
    need(std::isfinite(t), "state: the clock must be finite");
    for (const auto& e : heap) {
        const bool agv_event = e.kind == E_AGV_ARRIVE || e.kind == E_DEPOT_DONE;
        const bool picker_event = e.kind == E_PICKER_ARRIVE || e.kind == E_PICK_DONE;
        need((agv_event && e.agent >= 0 && e.agent < m.V) || (picker_event && e.agent >= 0 && e.agent < m.P) ||
                 e.kind == E_ORDER_RELEASE,
             "state: an event of an unknown kind or agent");
        need(std::isfinite(e.t), "state: an event at a time that is not finite (the event loop would never reach it)");
        if (e.kind == E_AGV_ARRIVE) need(tgt[e.agent] >= 0, "state: an AGV arriving with no target");
        if (e.kind == E_PICKER_ARRIVE) need(tgt[V + e.agent] >= 0, "state: a picker arriving with no target");
        if (e.kind == E_PICK_DONE)
            need(pk_serving[e.agent] >= 0 && pk_serving[e.agent] < m.V && tgt[V + e.agent] >= 0 &&
                     !queues[static_cast<std::size_t>(tgt[V + e.agent])].empty(),
                 "state: a pick done by a picker serving no queued AGV");
    }
    for (std::size_t j = 0; j < order_locs.size(); ++j)
        need(order_locs[j] >= m.n_delivery && order_locs[j] < m.L, "state: an order line outside the item locations");
    for (int k = 0; k < n_orders(); ++k)
        need(order_offsets[k + 1] >= order_offsets[k], "state: order offsets must not decrease");
    for (std::size_t v = 0; v < V; ++v)
        need(agv_state[v] >= A_IDLE && agv_state[v] <= A_RETIRED && agv_order[v] >= -1 && agv_order[v] < n_orders(),
             "state: an AGV with an unknown state or order");
    for (std::size_t p = 0; p < P; ++p)
        need(pk_state[p] >= P_IDLE && pk_state[p] <= P_PICK && pk_serving[p] >= -1 && pk_serving[p] < m.V,
             "state: a picker with an unknown state or AGV");
    need_size(loc_blocked_until, L, "state.loc_blocked_until");
    for (std::size_t l = 0; l < L; ++l) {
        need(loc_picker[l] >= -1 && loc_picker[l] < m.P, "state: a location held by an unknown picker");
        for (int v : queues[l]) need(v >= 0 && v < m.V, "state: an unknown AGV in a queue");
    }
}

PtgTryResult ptg_rollout_try(const PtgModel& model, const PtgState& start, const std::vector<std::int64_t>& agv_action,
                             const std::vector<std::int64_t>& picker_action, const std::vector<std::int64_t>* future_offsets,
                             const std::vector<int>* future_locs, const std::vector<int>* future_units,
                             double horizon_s, PtgDraws* draws) {
    need(!start.done, "the episode is over: a try needs a running one");
    need(draws != nullptr || model.replenish_p == 0,
         "locations are replenished at random: a try needs its draws one at a time (PtgDraws)");
    need(draws != nullptr || model.pick_noise == 0 || start.pick_factors != nullptr,
         "pick times are random but the snapshot has no pick_factors and the try no draws");
    need_size(agv_action, static_cast<std::size_t>(model.V), "agv_action");
    need_size(picker_action, static_cast<std::size_t>(model.P), "picker_action");
    Twin twin(model, start, draws);
    PtgState& s = twin.state();
    std::make_heap(s.heap.begin(), s.heap.end(), Later());
    if (future_offsets != nullptr) twin.replace_future(*future_offsets, *future_locs, *future_units);
    const std::int64_t steps0 = s.steps;
    twin.step(agv_action.data(), picker_action.data());
    const double stop = horizon_s < 0 ? kInf : s.t + horizon_s;
    std::vector<std::int64_t> agv(model.V), picker(model.P);
    while (!s.done && s.t < stop) {
        twin.cn_act(agv, picker);
        twin.step(agv.data(), picker.data());
    }
    return PtgTryResult{s.lines_done, s.t, s.steps - steps0};
}

}  // namespace warehouse
