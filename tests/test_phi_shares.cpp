// phi split over the ranks of a group (core/measure/packing_fraction.hpp,
// count_phi): the shares' counts added give measure_phi's bits, whatever
// the number of shares and however the points divide among them.
#include <catch2/catch.hpp>
#include <cstring>
#include <vector>

#include "core/build/grain_packing.hpp"
#include "core/measure/packing_fraction.hpp"
#include "core/system/system.hpp"

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST_CASE("phi counted in shares and added is measure_phi to the bit - random and sobol on 1 to 5 shares", "[phi]") {
  // a packing of 8 grains: spheres and hulls both count
  const gp::System s = gp::grain_packing(8, 2.0, 3);
  for (auto sampler : {gp::PhiOptions::Sampler::random, gp::PhiOptions::Sampler::sobol}) {
    gp::PhiOptions po;
    po.sampler = sampler;
    po.points = 20'011;  // divides evenly among none of the share counts, nor into whole blocks
    po.replicas = 7;
    po.seed = 42;
    const gp::PhiResult one = gp::measure_phi(s, po);
    REQUIRE(one.hulls > 0);
    for (int shares = 1; shares <= 5; ++shares) {
      INFO((sampler == gp::PhiOptions::Sampler::sobol ? "sobol" : "random") << ", " << shares << " shares");
      gp::PhiCounts total;
      for (int k = 0; k < shares; ++k) {
        const gp::PhiCounts c = gp::count_phi(s, po, k, shares);
        if (total.hits.empty()) total = c;
        else
          for (std::size_t r = 0; r < c.hits.size(); ++r) total.hits[r] += c.hits[r];
        // every share sees the same grains' hulls
        CHECK(c.hulls == one.hulls);
      }
      const gp::PhiResult split = gp::phi_from_counts(total, po);
      CHECK(same_bits(split.phi, one.phi));
      CHECK(same_bits(split.phi_err, one.phi_err));
      CHECK(split.points == one.points);
    }
  }
  CHECK_THROWS_AS(gp::count_phi(s, gp::PhiOptions{}, 2, 2), std::invalid_argument);
}
