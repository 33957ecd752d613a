// Python face of the order draws (warehouse/envs/ptg/order_draws.py): numpy's bit generator in, arrays out.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cstring>
#include <optional>
#include <string>

#include "warehouse/order_draws.hpp"

namespace py = pybind11;
using warehouse::BitGen;

namespace {

// Holds a numpy BitGenerator's lock (as Generator's own methods do) and exposes its bitgen_t.
class LockedBits {
public:
    explicit LockedBits(const py::object& bit_generator) {
        if (!py::hasattr(bit_generator, "capsule") || !py::hasattr(bit_generator, "lock"))
            throw py::type_error("expected a numpy BitGenerator (Generator.bit_generator), got " +
                                 std::string(py::str(py::type::of(bit_generator))));
        capsule_ = bit_generator.attr("capsule").cast<py::capsule>();
        if (capsule_.name() == nullptr || std::strcmp(capsule_.name(), "BitGenerator") != 0)
            throw py::type_error("the bit generator's capsule is not numpy's \"BitGenerator\"");
        bits_ = capsule_.get_pointer<BitGen>();
        lock_ = bit_generator.attr("lock");
        lock_.attr("acquire")();
    }
    ~LockedBits() { lock_.attr("release")(); }
    LockedBits(const LockedBits&) = delete;
    LockedBits& operator=(const LockedBits&) = delete;
    BitGen& bits() { return *bits_; }

private:
    py::capsule capsule_;
    py::object lock_;
    BitGen* bits_ = nullptr;
};

using Int64s = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;

const double* weights_of(const std::optional<Doubles>& p, std::int64_t population) {
    if (!p) return nullptr;
    if (p->ndim() != 1 || p->size() != population)
        throw py::value_error("p must hold one probability per item: " + std::to_string(population) + " of them, got " +
                              std::to_string(p->size()));
    return p->data();
}

}  // namespace

void bind_order_draws(py::module_& m) {
    m.def(
        "choose_without_replacement",
        [](const py::object& bit_generator, std::int64_t population, std::int64_t size, std::optional<Doubles> p) {
            const double* w = weights_of(p, population);
            // sized within [0, population], so a size past the population is refused by the draw's own check
            // rather than first allocated
            py::array_t<std::int64_t> out(std::max<std::int64_t>(0, std::min(size, population)));
            LockedBits locked(bit_generator);
            if (w == nullptr) warehouse::choose_uniform(locked.bits(), population, size, out.mutable_data());
            else warehouse::choose_weighted(locked.bits(), w, population, size, out.mutable_data());
            return out;
        },
        py::arg("bit_generator"), py::arg("population"), py::arg("size"), py::arg("p") = py::none(),
        "numpy's Generator.choice(population, size, replace=False, p=p), drawn on the same bit generator");
    m.def(
        "draw_order_locations",
        [](const py::object& bit_generator, const py::array& counts_in, std::optional<Doubles> weights,
           std::int64_t n_items, std::int32_t offset) {
            // forcecast alone truncated 1.7 lines to 1: only whole numbers are counts
            const char kind = counts_in.dtype().kind();
            if (kind != 'i' && kind != 'u')
                throw py::type_error(std::string("counts must be integers (one line count per order), got dtype ") +
                                     std::string(py::str(counts_in.dtype())));
            const auto counts = Int64s::ensure(counts_in);
            if (!counts) throw py::error_already_set();
            if (counts.ndim() != 1) throw py::value_error("counts must be one line count per order");
            const double* w = weights_of(weights, n_items);
            warehouse::OrderLocations draw;
            {
                LockedBits locked(bit_generator);
                draw = warehouse::draw_order_locations(locked.bits(), counts.data(), counts.size(), w, n_items, offset);
            }
            py::array_t<std::int64_t> offsets(static_cast<py::ssize_t>(draw.offsets.size()));
            std::copy(draw.offsets.begin(), draw.offsets.end(), offsets.mutable_data());
            py::array_t<std::int32_t> locations(static_cast<py::ssize_t>(draw.locations.size()));
            std::copy(draw.locations.begin(), draw.locations.end(), locations.mutable_data());
            return py::make_tuple(offsets, locations);
        },
        py::arg("bit_generator"), py::arg("counts"), py::arg("weights"), py::arg("n_items"), py::arg("offset"),
        "for each order in turn, counts[i] distinct items drawn as numpy's choice(replace=False) draws them, sorted, "
        "plus offset: (offsets, locations), order i holding locations[offsets[i]:offsets[i+1]]");
}
