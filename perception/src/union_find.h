#pragma once
// Union-find over indices 0..n-1 held in a vector (parent[i] == i: a root),
// with path halving: the superpixels' runs, part merging's groups and the
// junction split's patches. Internal to vsgrasp_perception.
#include <algorithm>
#include <vector>

namespace vsgrasp {

inline int unionFindRoot(std::vector<int>& parent, int a) {
  while (parent[std::size_t(a)] != a) a = parent[std::size_t(a)] = parent[std::size_t(parent[std::size_t(a)])];
  return a;
}

// Joins the sets of a and b under the smaller root, so a set's root is its
// lowest index.
inline void unionFindJoin(std::vector<int>& parent, int a, int b) {
  a = unionFindRoot(parent, a), b = unionFindRoot(parent, b);
  if (a != b) parent[std::size_t(std::max(a, b))] = std::min(a, b);
}

}  // namespace vsgrasp
