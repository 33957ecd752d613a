// Internal: range checks for node ids passed next to a graph.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace warehouse::detail {

inline void check_ids(const char* what, const std::int32_t* ids, std::int64_t count, std::int64_t n) {
    if (count > 0 && ids == nullptr) throw std::invalid_argument(std::string(what) + " is missing");
    for (std::int64_t i = 0; i < count; ++i) {
        if (ids[i] < 0 || ids[i] >= n)
            throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "] = " +
                                        std::to_string(ids[i]) + " is out of range [0, " + std::to_string(n) +
                                        ")");
    }
}

}  // namespace warehouse::detail
