// The STL reader and its checks before gmsh (codegen/src/mesh/stl_check.cpp) on arbitrary bytes.
#include "fuzz_main.hpp"
#include "proprio/codegen/stl.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return fuzz_one(data, size, [](const std::string& bytes) {
    const proprio::codegen::StlSurface s = proprio::codegen::parse_stl(bytes, "fuzz.stl");
    proprio::codegen::check_stl_surface(s, 1e-3, "fuzz.stl");
  });
}
