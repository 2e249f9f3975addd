// Test names must survive ctest's discovery: catch_discover_tests passes
// each name to Catch as a test spec, where ',' means "or", and builds a
// CMake list, where ';' separates and '[' ']' stop the splitting. A name
// with one of them silently runs nothing or swallows its neighbours.
#include <catch2/catch.hpp>

#include <string>

TEST_CASE("Every test name is safe for ctest discovery", "[names]") {
  const auto& tests = Catch::getRegistryHub().getTestCaseRegistry().getAllTests();
  REQUIRE(tests.size() > 50);
  for (const Catch::TestCase& t : tests) {
    INFO(t.name);
    CHECK(t.name.find_first_of(",;[]\\") == std::string::npos);
  }
}
