// Union-find over an index array, with the smaller index as the root (so parent[p] <= p holds and
// one pass in index order flattens every tree); path halving. For the stages' connected components.
#pragma once

#include <cstdint>

namespace roomsense::algo {

inline std::int32_t find_root(std::int32_t* parent, std::int32_t p) {
    while (parent[p] != p) {
        parent[p] = parent[parent[p]];
        p = parent[p];
    }
    return p;
}

inline void unite(std::int32_t* parent, std::int32_t a, std::int32_t b) {
    a = find_root(parent, a);
    b = find_root(parent, b);
    if (a < b) parent[b] = a;
    else if (b < a)
        parent[a] = b;
}

}  // namespace roomsense::algo
