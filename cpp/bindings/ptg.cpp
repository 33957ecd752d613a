// Python face of the rollout planner's native try (used by warehouse/heuristics/rollout_native.py only).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "warehouse/ptg_rollout.hpp"

namespace py = pybind11;
using warehouse::PtgModel;
using warehouse::PtgState;

namespace {

// Any numeric array or sequence as a vector of T, through one buffer copy (pybind11's list caster would make a
// Python object of every element: a third of a try's time went there for a future's orders). `label` names it.
template <class T>
std::vector<T> vector_of(const py::handle& obj, const std::string& label) {
    auto a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(obj);
    if (!a) throw py::value_error(label + " is not a numeric array");
    return std::vector<T>(a.data(), a.data() + a.size());
}

// dict[name] as a vector of T; a missing key names itself
template <class T>
std::vector<T> field(const py::dict& d, const char* name) {
    if (!d.contains(name)) throw py::value_error(std::string("ptg rollout state: missing field ") + name);
    return vector_of<T>(d[name], std::string("ptg rollout state: field ") + name);
}

// A try's future orders: None (the episode's own) or (offsets, locations, units); `what` names it in the error.
warehouse::PtgFuture future_of(const py::handle& future, const char* what) {
    warehouse::PtgFuture f;
    if (future.is_none()) return f;
    auto parts = future.cast<py::tuple>();
    if (parts.size() != 3) throw py::value_error(std::string(what) + " must be (offsets, locations, units) or None");
    f.real = false;
    f.offsets = vector_of<std::int64_t>(parts[0], "ptg rollout: future offsets");
    f.locs = vector_of<int>(parts[1], "ptg rollout: future locations");
    f.units = vector_of<int>(parts[2], "ptg rollout: future units");
    return f;
}

template <class T>
T scalar(const py::dict& d, const char* name) {
    if (!d.contains(name)) throw py::value_error(std::string("ptg rollout state: missing field ") + name);
    return d[name].cast<T>();
}

PtgState state_from(const PtgModel& m, const py::dict& d) {
    PtgState s;
    s.t = scalar<double>(d, "t");
    s.seq = scalar<std::int64_t>(d, "seq");
    s.steps = scalar<std::int64_t>(d, "steps");
    const auto ht = field<double>(d, "heap_t");
    const auto hs = field<std::int64_t>(d, "heap_seq");
    const auto hk = field<int>(d, "heap_kind");
    const auto ha = field<int>(d, "heap_agent");
    if (hs.size() != ht.size() || hk.size() != ht.size() || ha.size() != ht.size())
        throw py::value_error("ptg rollout state: heap_t, heap_seq, heap_kind and heap_agent differ in length");
    for (std::size_t i = 0; i < ht.size(); ++i) s.heap.push_back({ht[i], hs[i], hk[i], ha[i]});
    s.order_offsets = field<std::int64_t>(d, "order_offsets");
    s.order_locs = field<int>(d, "order_locs");
    s.order_units = field<int>(d, "order_units");
    s.release_t = field<double>(d, "release_t");
    s.next_order = scalar<int>(d, "next_order");
    s.orders_done = scalar<int>(d, "orders_done");
    s.lines_done = scalar<std::int64_t>(d, "lines_done");
    s.cur = field<int>(d, "cur");
    s.tgt = field<int>(d, "tgt");
    s.agv_state = field<int>(d, "agv_state");
    s.agv_order = field<int>(d, "agv_order");
    s.agv_remaining = field<int>(d, "agv_remaining");
    s.agv_need = field<std::uint8_t>(d, "agv_need");
    s.agv_units = field<int>(d, "agv_units");
    s.agv_arrive_t = field<double>(d, "agv_arrive_t");
    s.pk_state = field<int>(d, "pk_state");
    s.pk_serving = field<int>(d, "pk_serving");
    s.loc_agv_count = field<int>(d, "loc_agv_count");
    s.loc_picker = field<int>(d, "loc_picker");
    const auto qo = field<std::int64_t>(d, "queue_offsets");
    const auto qa = field<int>(d, "queue_agents");
    if (qo.size() != static_cast<std::size_t>(m.L) + 1 || qo.front() != 0 ||
        static_cast<std::size_t>(qo.back()) != qa.size())
        throw py::value_error("ptg rollout state: queue_offsets must hold L + 1 offsets into queue_agents");
    for (int l = 0; l < m.L; ++l)   // every one before any is used: decreasing ones were a memmove of a null range
        if (qo[l + 1] < qo[l] || qo[l + 1] > static_cast<std::int64_t>(qa.size()))
            throw py::value_error("ptg rollout state: queue_offsets must not decrease nor pass queue_agents' end");
    s.queues.resize(m.L);
    for (int l = 0; l < m.L; ++l) s.queues[l].assign(qa.begin() + qo[l], qa.begin() + qo[l + 1]);
    s.loc_blocked_until = field<double>(d, "loc_blocked_until");
    s.agv_mask = field<std::uint8_t>(d, "agv_mask");
    s.pk_row = field<std::uint8_t>(d, "pk_row");
    s.n_pk_opts = scalar<int>(d, "n_pk_opts");
    if (d.contains("pick_factors"))
        s.pick_factors = std::make_shared<const std::vector<double>>(field<double>(d, "pick_factors"));
    s.check(m);
    return s;
}

// A try's draws from a Python object with pick_factor() and random() (a copy of the env's generator): called
// with the GIL held, one draw at a time, as the try plays.
class PyDraws : public warehouse::PtgDraws {
public:
    explicit PyDraws(const py::object& source) : pick_(source.attr("pick_factor")), uniform_(source.attr("random")) {}
    double pick_factor() override { return pick_().cast<double>(); }
    double uniform() override { return uniform_().cast<double>(); }

private:
    py::object pick_, uniform_;
};

}  // namespace

void bind_ptg(py::module_& m) {
    auto rollout_model = py::class_<PtgModel>(m, "PtgRolloutModel",
                         "A PTG layout's distances and the workers' times, for native rollout tries")
        .def(py::init([](int V, int P, int n_delivery, py::array_t<double, py::array::c_style | py::array::forcecast> from,
                         double agv_speed, double picker_speed, double pick_s, double pick_unit_s, double depot_s,
                         double max_time_s, double idle_tick_s, std::int64_t max_steps, double cn_weight, int pick_noise,
                         double replenish_p, double replenish_s) {
                 if (from.ndim() != 2 || from.shape(0) != from.shape(1))
                     throw py::value_error("PtgRolloutModel: from must be a square [L, L] array of metres");
                 PtgModel model;
                 model.V = V;
                 model.P = P;
                 model.L = static_cast<int>(from.shape(0));
                 model.n_delivery = n_delivery;
                 model.from.assign(from.data(), from.data() + from.size());
                 model.agv_speed = agv_speed;
                 model.picker_speed = picker_speed;
                 model.pick_s = pick_s;
                 model.pick_unit_s = pick_unit_s;
                 model.depot_s = depot_s;
                 model.max_time_s = max_time_s;
                 model.idle_tick_s = idle_tick_s;
                 model.max_steps = max_steps;
                 model.cn_weight = cn_weight;
                 model.pick_noise = pick_noise;
                 model.replenish_p = replenish_p;
                 model.replenish_s = replenish_s;
                 model.check();   // std::invalid_argument reaches Python as ValueError
                 return model;
             }),
             py::arg("n_agvs"), py::arg("n_pickers"), py::arg("n_delivery"), py::arg("from_m"), py::arg("agv_speed"),
             py::arg("picker_speed"), py::arg("pick_s"), py::arg("pick_unit_s"), py::arg("depot_s"),
             py::arg("max_time_s"), py::arg("idle_tick_s"), py::arg("max_steps"), py::arg("cn_weight"),
             py::arg("pick_noise") = 0, py::arg("replenish_p") = 0.0, py::arg("replenish_s") = 0.0)
        .def(
            "snapshot",
            [](const PtgModel& model, const py::dict& fields) { return state_from(model, fields); },
            py::arg("fields"), "A PtgRolloutState from the fields of a running episode (NativeTries.snapshot_fields)")
        .def(
            "play",
            [](const PtgModel& model, const PtgState& state, const std::vector<std::int64_t>& agv_action,
               const std::vector<std::int64_t>& picker_action, py::object future, double horizon_s, py::object draws) {
                const warehouse::PtgFuture f = future_of(future, "play: future");
                // Draws that call Python keep the GIL; without them the try runs with it released. (Declared in
                // this order, the GIL is taken back before the draws' Python objects are dropped.)
                std::optional<PyDraws> source;
                std::optional<py::gil_scoped_release> release;
                if (draws.is_none())
                    release.emplace();
                else
                    source.emplace(draws);
                // std::invalid_argument reaches Python as ValueError
                const auto r = warehouse::ptg_rollout_try(model, state, agv_action, picker_action,
                                                          f.real ? nullptr : &f.offsets, f.real ? nullptr : &f.locs,
                                                          f.real ? nullptr : &f.units, horizon_s,
                                                          source ? &*source : nullptr);
                release.reset();
                return py::make_tuple(r.lines_done, r.t, r.steps);
            },
            py::arg("state"), py::arg("agv_action"), py::arg("picker_action"), py::arg("future"), py::arg("horizon_s"),
            py::arg("draws") = py::none(),
            "Copy state, replace its untaken orders with future (offsets, locations, units) unless None, step the "
            "joint action, play CN for horizon_s seconds (< 0: to the end). draws: None (the snapshot's pick_factors "
            "serve) or an object with pick_factor() and random(), asked for each draw in turn (needed with "
            "replenishment). Returns (lines picked, clock s, steps).");
    rollout_model.def(
        "play_many",
        [](const PtgModel& model, const PtgState& state, const std::vector<std::int64_t>& agv_action,
           const std::vector<std::int64_t>& picker_action, const py::list& futures, double horizon_s, int threads) {
            std::vector<warehouse::PtgFuture> parts;
            parts.reserve(futures.size());
            for (const py::handle f : futures) parts.push_back(future_of(f, "play_many: each future"));
            std::vector<warehouse::PtgTryResult> r;
            {
                py::gil_scoped_release release;
                r = warehouse::ptg_rollout_tries(model, state, agv_action, picker_action, parts, horizon_s, threads);
            }
            py::array_t<double> out({static_cast<py::ssize_t>(r.size()), static_cast<py::ssize_t>(2)});
            auto o = out.mutable_unchecked<2>();
            for (std::size_t i = 0; i < r.size(); ++i) {
                o(static_cast<py::ssize_t>(i), 0) = static_cast<double>(r[i].lines_done);
                o(static_cast<py::ssize_t>(i), 1) = r[i].t;
            }
            return out;
        },
        py::arg("state"), py::arg("agv_action"), py::arg("picker_action"), py::arg("futures"), py::arg("horizon_s"),
        py::arg("threads") = 1,
        "play() of one joint action against each of futures (each None or (offsets, locations, units)), shared "
        "among up to threads threads (0: all); the same results for any thread count. Not with replenishment "
        "(its draws come from Python one at a time). Returns [len(futures), 2]: lines picked, clock s.");
    py::class_<PtgState>(m, "PtgRolloutState", "A running PTG episode's state, as native rollout tries start from it")
        .def_readonly("t", &PtgState::t)
        .def_readonly("lines_done", &PtgState::lines_done)
        .def_property_readonly("n_orders", &PtgState::n_orders);
}
